#pragma once
// The DAVIS USB protocol (DAVIS240 and DAVIS346, FX2 and FX3 boards): device ids, the
// configuration modules and parameters, the bias encodings, the default configuration and
// the start/stop sequences. Everything here is plain data, so the live source stays a thin
// executor of it and the sequences are tested without a camera. docs/davis.md has sources.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace efio::davis {

inline constexpr std::uint16_t kVendorId = 0x152A;
inline constexpr std::uint16_t kProductFx2 = 0x841B;  ///< DAVIS240 generation (Cypress FX2)
inline constexpr std::uint16_t kProductFx3 = 0x841A;  ///< DAVIS346 generation (Cypress FX3)
inline constexpr std::uint8_t kDataEndpoint = 0x82;   ///< bulk IN
inline constexpr std::uint8_t kRequestConfig = 0xBF;  ///< vendor request: one parameter
inline constexpr std::uint16_t kRequiredLogicVersion = 18;
inline constexpr std::uint16_t kRequiredLogicPatch = 1;
inline constexpr std::uint8_t kRequiredFirmwareFx2 = 4;
inline constexpr std::uint8_t kRequiredFirmwareFx3 = 6;

/// Configuration modules (wValue of the vendor request).
namespace module {
inline constexpr std::uint8_t mux = 0, dvs = 1, aps = 2, imu = 3, extinput = 4, bias = 5, sysinfo = 6, usb = 9;
}
namespace param {
// MUX
inline constexpr std::uint8_t mux_run = 0, mux_timestamp_run = 1, mux_timestamp_reset = 2, mux_run_chip = 3,
                              mux_drop_extinput_on_stall = 4, mux_drop_dvs_on_stall = 5;
// DVS
inline constexpr std::uint8_t dvs_size_columns = 0, dvs_size_rows = 1, dvs_orientation = 2, dvs_run = 3;
// APS
inline constexpr std::uint8_t aps_size_columns = 0, aps_size_rows = 1, aps_orientation = 2, aps_run = 4,
                              aps_exposure = 12, aps_frame_interval = 13;
// IMU
inline constexpr std::uint8_t imu_type = 0, imu_orientation = 1, imu_run_accel = 2, imu_run_gyro = 3, imu_run_temp = 4,
                              imu_sample_rate_divider = 5, imu_accel_dlpf = 6, imu_accel_full_scale = 7,
                              imu_gyro_dlpf = 9, imu_gyro_full_scale = 10;
// EXTINPUT
inline constexpr std::uint8_t extinput_run_detector = 0;
// SYSINFO (read only)
inline constexpr std::uint8_t sysinfo_logic_version = 0, sysinfo_chip_id = 1, sysinfo_logic_clock = 3,
                              sysinfo_adc_clock = 4, sysinfo_usb_clock = 5, sysinfo_clock_deviation = 6,
                              sysinfo_logic_patch = 7;
// USB
inline constexpr std::uint8_t usb_run = 0, usb_early_packet_delay = 1;
}  // namespace param

enum class Chip { Davis240, Davis346 };

struct ChipInfo {
  Chip chip;
  const char* name;
  int width, height;  ///< DVS and APS array, columns x rows
};
ChipInfo chipInfo(Chip chip);
/// "davis240c" (or "davis240", "davis240a/b") and "davis346" ("davis346a/b/c").
Chip chipFromName(std::string_view name);
/// SYSINFO chip id: 0-2 DAVIS240A/B/C, 4/5/9 DAVIS346A/B/C; others are not supported.
Chip chipFromId(std::uint32_t id);

/// A coarse-fine (current) bias register.
struct CoarseFineBias {
  std::uint8_t coarse = 0, fine = 0;  ///< 0-7, 0-255
  bool enabled = true, sex_n = true, type_normal = true, current_level_normal = true;
  std::uint16_t encode() const;
};
/// A shifted-source bias register (mode: 0 shifted source, 1 high impedance, 2 tied to rail).
struct ShiftedSourceBias {
  std::uint8_t ref = 0, reg = 0, mode = 0, voltage_level = 0;  ///< voltage level: 0 split gate
  std::uint16_t encode() const;
};
/// A voltage (VDAC) bias register of the DAVIS346.
struct VdacBias {
  std::uint8_t voltage = 0, current = 0;  ///< 0-63, 0-7
  std::uint16_t encode() const;
};

/// One configuration write (module, parameter, 32-bit value) or a pause.
struct Step {
  enum Kind { Write, Wait } kind = Write;
  std::uint8_t module = 0, param = 0;
  std::uint32_t value = 0;  ///< the value, or the pause in ms
  static Step write(std::uint8_t m, std::uint8_t p, std::uint32_t v) { return {Write, m, p, v}; }
  static Step wait(std::uint32_t ms) { return {Wait, 0, 0, ms}; }
  friend bool operator==(const Step&, const Step&) = default;
};

/// What the user sets; the rest of the configuration is the chip's default.
struct DeviceSettings {
  double exposure_us = 4000;         ///< APS exposure
  double frame_interval_us = 40000;  ///< APS frame period (25 Hz)
  int accel_full_scale = 1;          ///< 0-3: ±2/4/8/16 g
  int gyro_full_scale = 1;           ///< 0-3: ±250/500/1000/2000 °/s
  int imu_dlpf = 1;                  ///< digital low-pass filter setting of the MPU
  int imu_rate_divider = 0;          ///< 1 kHz / (1 + divider)
  bool aps = true, imu = true, dvs = true;
};

/// µs of the user to cycles of the APS ADC clock (MHz, already corrected by the deviation).
std::uint32_t microsecondsToCycles(double us, double adc_clock_mhz);

/// The default biases of the chip (libcaer's), then the APS, IMU and USB settings.
std::vector<Step> defaultConfiguration(Chip chip, const DeviceSettings& s, double adc_clock_mhz);
/// Before streaming: every producer off, then a 10 ms pause. The source then clears the
/// endpoint's halt and submits its bulk transfers before `startSequence`.
std::vector<Step> haltSequence();
/// Chip on (200 ms for the biases to settle), USB, timestamps and multiplexer on (50 ms),
/// then the producers `s` enables.
std::vector<Step> startSequence(const DeviceSettings& s);
/// The start in reverse: producers off, then multiplexer, timestamps, USB, chip.
std::vector<Step> stopSequence();

}  // namespace efio::davis
