// Writes a ROS 2 bag file in rosbag2's SQLite schema, in one transaction.
#include <sqlite3.h>

#include <memory>
#include <string>

#include "efio/core/error.hpp"
#include "storage_writer.hpp"

namespace efio::bag::ros2 {

namespace {

// The tables of rosbag2's sqlite3 storage (its schema version 4, as Iron and later write).
constexpr const char* kSchema = R"sql(
PRAGMA journal_mode = MEMORY;
PRAGMA synchronous = OFF;
CREATE TABLE schema(schema_version INTEGER PRIMARY KEY, ros_distro TEXT NOT NULL);
CREATE TABLE metadata(id INTEGER PRIMARY KEY, metadata_version INTEGER NOT NULL, metadata TEXT NOT NULL);
CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL,
                    serialization_format TEXT NOT NULL, offered_qos_profiles TEXT NOT NULL,
                    type_description_hash TEXT NOT NULL);
CREATE TABLE message_definitions(id INTEGER PRIMARY KEY, topic_type TEXT NOT NULL, encoding TEXT NOT NULL,
                                 encoded_message_definition TEXT NOT NULL, type_description_hash TEXT NOT NULL);
CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL, timestamp INTEGER NOT NULL, data BLOB NOT NULL);
CREATE INDEX timestamp_idx ON messages (timestamp ASC);
INSERT INTO schema VALUES (4, 'efio');
BEGIN;
)sql";

using Statement = std::unique_ptr<sqlite3_stmt, decltype(&sqlite3_finalize)>;

class SqliteWriter final : public StorageWriter {
 public:
  explicit SqliteWriter(const std::filesystem::path& file) : file_(file.string()) {
    sqlite3* db = nullptr;
    const int rc = sqlite3_open_v2(file_.c_str(), &db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, nullptr);
    db_.reset(db);
    if (rc != SQLITE_OK) fail("cannot create");
    if (sqlite3_exec(db_.get(), kSchema, nullptr, nullptr, nullptr) != SQLITE_OK) fail("SQL");
    insert_ = prepare("INSERT INTO messages (topic_id, timestamp, data) VALUES (?, ?, ?)");
  }

  void addTopic(std::uint16_t id, const std::string& name, const std::string& type, const std::string& definition) override {
    const Statement q = prepare("INSERT INTO topics VALUES (?, ?, ?, 'cdr', '', '')");
    sqlite3_bind_int64(q.get(), 1, id);
    sqlite3_bind_text(q.get(), 2, name.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(q.get(), 3, type.c_str(), -1, SQLITE_TRANSIENT);
    if (sqlite3_step(q.get()) != SQLITE_DONE) fail("adding topic '" + name + "'");
    const Statement d = prepare("INSERT INTO message_definitions (topic_type, encoding, encoded_message_definition, "
                                "type_description_hash) VALUES (?, 'ros2msg', ?, '')");
    sqlite3_bind_text(d.get(), 1, type.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(d.get(), 2, definition.c_str(), -1, SQLITE_TRANSIENT);
    if (sqlite3_step(d.get()) != SQLITE_DONE) fail("adding the definition of " + type);
  }

  void write(std::uint16_t topic, Timestamp t, const std::vector<std::uint8_t>& bytes) override {
    sqlite3_stmt* q = insert_.get();
    sqlite3_reset(q);
    sqlite3_bind_int64(q, 1, topic);
    sqlite3_bind_int64(q, 2, t);
    sqlite3_bind_blob64(q, 3, bytes.data(), bytes.size(), SQLITE_STATIC);
    if (sqlite3_step(q) != SQLITE_DONE) fail("adding a message");
  }

  void close() override {
    if (!db_) return;
    insert_.reset();
    if (sqlite3_exec(db_.get(), "COMMIT;", nullptr, nullptr, nullptr) != SQLITE_OK) fail("committing");
    db_.reset();
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw FileError(file_, "cannot write ROS 2 bag: " + what + ": " + (db_ ? sqlite3_errmsg(db_.get()) : "out of memory"));
  }
  Statement prepare(const char* sql) {
    sqlite3_stmt* q = nullptr;
    const int rc = sqlite3_prepare_v2(db_.get(), sql, -1, &q, nullptr);
    Statement statement(q, sqlite3_finalize);
    if (rc != SQLITE_OK) fail("SQL");
    return statement;
  }

  std::string file_;
  std::unique_ptr<sqlite3, decltype(&sqlite3_close)> db_{nullptr, sqlite3_close};
  Statement insert_{nullptr, sqlite3_finalize};
};

}  // namespace

std::unique_ptr<StorageWriter> createSqlite(const std::filesystem::path& file) { return std::make_unique<SqliteWriter>(file); }

}  // namespace efio::bag::ros2
