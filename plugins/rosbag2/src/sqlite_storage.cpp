// ROS 2 bags in SQLite (rosbag2_storage_default_plugins' sqlite3): a table `topics` (id,
// name, type, serialization_format, ...) and a table `messages` (id, topic_id, timestamp,
// data), indexed on timestamp. Read-only, one message at a time through a prepared
// statement, so memory stays bounded.
#include <sqlite3.h>

#include <memory>
#include <string>

#include "efio/core/error.hpp"
#include "storage.hpp"

namespace efio::bag::ros2 {

namespace {

using Statement = std::unique_ptr<sqlite3_stmt, decltype(&sqlite3_finalize)>;

class SqliteStorage final : public Storage {
 public:
  explicit SqliteStorage(std::string path) : path_(std::move(path)) {
    sqlite3* db = nullptr;
    const int rc = sqlite3_open_v2(path_.c_str(), &db, SQLITE_OPEN_READONLY, nullptr);
    db_.reset(db);  // allocated even when the open failed
    if (rc != SQLITE_OK) fail("cannot open");
    const Statement q = prepare("SELECT id, name, type, serialization_format FROM topics ORDER BY id");
    while (step(q.get())) {
      ids_.push_back(sqlite3_column_int64(q.get(), 0));
      topics_.push_back({text(q.get(), 1), text(q.get(), 2), text(q.get(), 3)});
    }
  }

  const std::vector<StoredTopic>& topics() const override { return topics_; }

  void select(const std::vector<std::size_t>& topics) override {
    std::string ids;
    for (std::size_t t : topics) {
      if (!ids.empty()) ids += ',';
      ids += std::to_string(ids_.at(t));
    }
    // The timestamp index gives the order; ties in the order of writing.
    messages_ = prepare("SELECT topic_id, timestamp, data FROM messages WHERE topic_id IN (" + ids +
                        ") ORDER BY timestamp, id");
  }

  bool next(StoredMessage& m) override {
    sqlite3_stmt* q = messages_.get();
    if (!q || !step(q)) return false;
    const auto id = sqlite3_column_int64(q, 0);
    std::size_t index = 0;
    while (index < ids_.size() && ids_[index] != id) ++index;
    if (index == ids_.size()) fail("a message of topic id " + std::to_string(id) + " that the topics table lacks");
    m.topic = index;
    m.time = sqlite3_column_int64(q, 1);
    blob(q, 2, m.data);
    return true;
  }

  std::optional<std::vector<std::uint8_t>> first(std::size_t topic) override {
    const Statement q = prepare("SELECT data FROM messages WHERE topic_id = " + std::to_string(ids_.at(topic)) +
                                " ORDER BY timestamp, id LIMIT 1");
    std::optional<std::vector<std::uint8_t>> out;
    if (step(q.get())) blob(q.get(), 0, out.emplace());
    return out;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw FileError(path_, "cannot read ROS 2 bag (SQLite): " + what + ": " +
                               (db_ ? sqlite3_errmsg(db_.get()) : "out of memory"));
  }
  Statement prepare(const std::string& sql) {
    sqlite3_stmt* q = nullptr;
    const int rc = sqlite3_prepare_v2(db_.get(), sql.c_str(), -1, &q, nullptr);
    Statement statement(q, sqlite3_finalize);
    if (rc != SQLITE_OK) fail("not a ROS 2 bag");
    return statement;
  }
  // One row; false when done.
  bool step(sqlite3_stmt* q) {
    const int rc = sqlite3_step(q);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    fail("reading");
  }
  static std::string text(sqlite3_stmt* q, int column) {
    const auto* t = sqlite3_column_text(q, column);
    return t ? reinterpret_cast<const char*>(t) : "";
  }
  static void blob(sqlite3_stmt* q, int column, std::vector<std::uint8_t>& out) {
    const auto* b = static_cast<const std::uint8_t*>(sqlite3_column_blob(q, column));
    out.assign(b, b + sqlite3_column_bytes(q, column));
  }

  std::string path_;
  std::unique_ptr<sqlite3, decltype(&sqlite3_close)> db_{nullptr, sqlite3_close};
  std::vector<std::int64_t> ids_;  // topic ids, parallel to topics_
  std::vector<StoredTopic> topics_;
  Statement messages_{nullptr, sqlite3_finalize};
};

}  // namespace

std::unique_ptr<Storage> openSqlite(const std::string& path) { return std::make_unique<SqliteStorage>(path); }

}  // namespace efio::bag::ros2
