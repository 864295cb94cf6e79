#include "efio/plugins/davis/protocol.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "efio/core/error.hpp"

namespace efio::davis {

ChipInfo chipInfo(Chip chip) {
  return chip == Chip::Davis240 ? ChipInfo{chip, "DAVIS240", 240, 180} : ChipInfo{chip, "DAVIS346", 346, 260};
}

Chip chipFromName(std::string_view name) {
  if (name == "davis240" || name == "davis240a" || name == "davis240b" || name == "davis240c") return Chip::Davis240;
  if (name == "davis346" || name == "davis346a" || name == "davis346b" || name == "davis346c") return Chip::Davis346;
  throw ConfigError("unknown DAVIS chip '" + std::string(name) + "' (expected davis240c or davis346)");
}

Chip chipFromId(std::uint32_t id) {
  if (id <= 2) return Chip::Davis240;
  if (id == 4 || id == 5 || id == 9) return Chip::Davis346;
  static const char* names[] = {"DAVIS240A", "DAVIS240B", "DAVIS240C", "DAVIS128", "DAVIS346A",
                                "DAVIS346B", "DAVIS640",  "DAVIS640H", "DAVIS208", "DAVIS346C"};
  throw DeviceError("DAVIS chip id " + std::to_string(id) + (id < 10 ? std::string(" (") + names[id] + ")" : std::string()) +
                    " is not supported (efio supports DAVIS240A/B/C and DAVIS346A/B/C)");
}

std::uint16_t CoarseFineBias::encode() const {
  return static_cast<std::uint16_t>((enabled ? 1u : 0u) | (sex_n ? 2u : 0u) | (type_normal ? 4u : 0u) |
                                    (current_level_normal ? 8u : 0u) | (unsigned{fine} << 4) | ((coarse & 7u) << 12));
}
std::uint16_t ShiftedSourceBias::encode() const {
  const unsigned m = mode == 1 ? 1u : mode == 2 ? 2u : 0u;
  const unsigned v = voltage_level == 1 ? 1u : voltage_level == 2 ? 2u : 0u;
  return static_cast<std::uint16_t>(m | (v << 2) | ((ref & 0x3Fu) << 4) | ((reg & 0x3Fu) << 10));
}
std::uint16_t VdacBias::encode() const { return static_cast<std::uint16_t>((voltage & 0x3Fu) | ((current & 7u) << 6)); }

std::uint32_t microsecondsToCycles(double us, double adc_clock_mhz) {
  return static_cast<std::uint32_t>(std::lround(std::max(0.0, us) * adc_clock_mhz));
}

namespace {

// The bias styles of libcaer's defaults: N and P transistors, normal or cascode.
CoarseFineBias nType(int coarse, int fine) { return {std::uint8_t(coarse), std::uint8_t(fine), true, true, true, true}; }
CoarseFineBias nCascode(int coarse, int fine) { return {std::uint8_t(coarse), std::uint8_t(fine), true, true, false, true}; }
CoarseFineBias pType(int coarse, int fine) { return {std::uint8_t(coarse), std::uint8_t(fine), true, false, true, true}; }
constexpr ShiftedSourceBias kShiftedSource{1, 33, 0, 0};

void biases240(std::vector<Step>& out) {
  auto b = [&](std::uint8_t reg, std::uint16_t v) { out.push_back(Step::write(module::bias, reg, v)); };
  b(0, nType(4, 39).encode());       // DiffBn
  b(1, nType(5, 255).encode());      // OnBn
  b(2, nType(4, 0).encode());        // OffBn
  b(3, nCascode(5, 185).encode());   // ApsCasEpc
  b(4, nCascode(5, 115).encode());   // DiffCasBnc
  b(5, nType(6, 219).encode());      // ApsROSFBn
  b(6, nType(5, 164).encode());      // LocalBufBn
  b(7, nType(5, 129).encode());      // PixInvBn
  b(8, pType(2, 58).encode());       // PrBp
  b(9, pType(1, 16).encode());       // PrSFBp
  b(10, pType(4, 25).encode());      // RefrBp
  b(11, nType(6, 91).encode());      // AEPdBn
  b(12, nType(5, 49).encode());      // LColTimeoutBn
  b(13, pType(4, 80).encode());      // AEPuXBp
  b(14, pType(7, 152).encode());     // AEPuYBp
  b(15, nType(5, 255).encode());     // IFThrBn
  b(16, nType(5, 255).encode());     // IFRefrBn
  b(17, nType(7, 215).encode());     // PadFollBn
  b(18, nType(6, 253).encode());     // ApsOverflowLevelBn
  b(19, nType(5, 254).encode());     // BiasBuffer
  b(20, kShiftedSource.encode());    // SSP
  b(21, kShiftedSource.encode());    // SSN
}

void biases346(std::vector<Step>& out) {
  auto b = [&](std::uint8_t reg, std::uint16_t v) { out.push_back(Step::write(module::bias, reg, v)); };
  b(0, VdacBias{27, 6}.encode());    // ApsOverflowLevel
  b(1, VdacBias{21, 6}.encode());    // ApsCas
  b(2, VdacBias{30, 7}.encode());    // AdcRefHigh
  b(3, VdacBias{1, 7}.encode());     // AdcRefLow
  b(4, VdacBias{21, 7}.encode());    // AdcTestVoltage
  b(8, nType(5, 164).encode());      // LocalBufBn
  b(9, nType(7, 215).encode());      // PadFollBn
  b(10, nType(4, 39).encode());      // DiffBn
  b(11, nType(5, 255).encode());     // OnBn
  b(12, nType(4, 1).encode());       // OffBn
  b(13, nType(5, 129).encode());     // PixInvBn
  b(14, pType(2, 58).encode());      // PrBp
  b(15, pType(1, 16).encode());      // PrSFBp
  b(16, pType(4, 25).encode());      // RefrBp
  b(17, pType(6, 20).encode());      // ReadoutBufBp
  b(18, nType(6, 219).encode());     // ApsROSFBn
  b(19, pType(5, 20).encode());      // AdcCompBp
  b(20, nType(0, 1).encode());       // ColSelLowBn
  b(21, pType(6, 60).encode());      // DACBufBp
  b(22, nType(5, 49).encode());      // LColTimeoutBn
  b(23, nType(6, 91).encode());      // AEPdBn
  b(24, pType(4, 80).encode());      // AEPuXBp
  b(25, pType(7, 152).encode());     // AEPuYBp
  b(26, nType(5, 255).encode());     // IFRefrBn
  b(27, nType(5, 255).encode());     // IFThrBn
  b(34, nType(5, 254).encode());     // BiasBuffer
  b(35, kShiftedSource.encode());    // SSP
  b(36, kShiftedSource.encode());    // SSN
}

}  // namespace

std::vector<Step> defaultConfiguration(Chip chip, const DeviceSettings& s, double adc_clock_mhz) {
  if (s.accel_full_scale < 0 || s.accel_full_scale > 3 || s.gyro_full_scale < 0 || s.gyro_full_scale > 3)
    throw ConfigError("IMU full scales are codes 0-3 (accelerometer ±2/4/8/16 g, gyroscope ±250/500/1000/2000 °/s)");
  if (!(s.exposure_us > 0) || !(s.frame_interval_us > 0))
    throw ConfigError("APS exposure and frame interval must be positive (µs)");
  std::vector<Step> out;
  if (chip == Chip::Davis240) biases240(out);
  else biases346(out);
  auto w = [&](std::uint8_t m, std::uint8_t p, std::uint32_t v) { out.push_back(Step::write(m, p, v)); };
  w(module::mux, param::mux_drop_dvs_on_stall, 0);
  w(module::mux, param::mux_drop_extinput_on_stall, 1);
  w(module::aps, param::aps_exposure, microsecondsToCycles(s.exposure_us, adc_clock_mhz));
  w(module::aps, param::aps_frame_interval, microsecondsToCycles(s.frame_interval_us, adc_clock_mhz));
  w(module::imu, param::imu_sample_rate_divider, static_cast<std::uint32_t>(s.imu_rate_divider));
  w(module::imu, param::imu_accel_dlpf, static_cast<std::uint32_t>(s.imu_dlpf));
  w(module::imu, param::imu_gyro_dlpf, static_cast<std::uint32_t>(s.imu_dlpf));
  w(module::imu, param::imu_accel_full_scale, static_cast<std::uint32_t>(s.accel_full_scale));
  w(module::imu, param::imu_gyro_full_scale, static_cast<std::uint32_t>(s.gyro_full_scale));
  w(module::usb, param::usb_early_packet_delay, 8);  // × 125 µs: a transfer at least every ms
  return out;
}

std::vector<Step> haltSequence() {
  return {Step::write(module::dvs, param::dvs_run, 0),           Step::write(module::aps, param::aps_run, 0),
          Step::write(module::imu, param::imu_run_accel, 0),     Step::write(module::imu, param::imu_run_gyro, 0),
          Step::write(module::imu, param::imu_run_temp, 0),      Step::write(module::extinput, param::extinput_run_detector, 0),
          Step::write(module::mux, param::mux_run, 0),           Step::write(module::mux, param::mux_timestamp_run, 0),
          Step::write(module::usb, param::usb_run, 0),           Step::write(module::mux, param::mux_run_chip, 0),
          Step::wait(10)};
}

std::vector<Step> startSequence(const DeviceSettings& s) {
  std::vector<Step> out{Step::write(module::mux, param::mux_run_chip, 1), Step::wait(200),
                        Step::write(module::usb, param::usb_run, 1),      Step::write(module::mux, param::mux_timestamp_run, 1),
                        Step::write(module::mux, param::mux_run, 1),      Step::wait(50)};
  if (s.dvs) out.push_back(Step::write(module::dvs, param::dvs_run, 1));
  if (s.aps) out.push_back(Step::write(module::aps, param::aps_run, 1));
  if (s.imu)
    for (std::uint8_t p : {param::imu_run_accel, param::imu_run_gyro, param::imu_run_temp})
      out.push_back(Step::write(module::imu, p, 1));
  out.push_back(Step::write(module::extinput, param::extinput_run_detector, 1));
  return out;
}

std::vector<Step> stopSequence() {
  return {Step::write(module::extinput, param::extinput_run_detector, 0), Step::write(module::imu, param::imu_run_temp, 0),
          Step::write(module::imu, param::imu_run_gyro, 0),               Step::write(module::imu, param::imu_run_accel, 0),
          Step::write(module::aps, param::aps_run, 0),                    Step::write(module::dvs, param::dvs_run, 0),
          Step::write(module::mux, param::mux_run, 0),                    Step::write(module::mux, param::mux_timestamp_run, 0),
          Step::write(module::usb, param::usb_run, 0),                    Step::write(module::mux, param::mux_run_chip, 0)};
}

}  // namespace efio::davis
