// rosbag2's SQLite storage (rosbag2_storage_sqlite3, schema versions 1-4)
// through Debian's libsqlite3. Files come from outside: every return code and
// every column is checked (a NULL where rosbag2 says NOT NULL is an error, not
// a crash), and message bytes are read with the incremental blob API into one
// reused buffer.
#include <sqlite3.h>

#include <yaml-cpp/yaml.h>
#include <cstdio>

#include <algorithm>
#include <cstring>
#include <filesystem>

#include "vsgrasp/clouds/error.h"
#include "vsgrasp/rosbag2/rosbag2_storage.h"

namespace fs = std::filesystem;

namespace vsgrasp::rosbag2 {
namespace {

// The reason of an SQLite failure, in words a user can act on.
std::string sqliteReason(sqlite3* db, int rc) {
  switch (rc & 0xff) {
    case SQLITE_NOTADB:
      return "not a SQLite database (a rosbag2 .db3 file)";
    case SQLITE_CORRUPT:
      return "the database is corrupt (" + std::string(db ? sqlite3_errmsg(db) : sqlite3_errstr(rc)) + ")";
    default:
      return db ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
  }
}

// One prepared statement; finalized by the destructor.
class Statement {
 public:
  Statement(sqlite3* db, const std::string& sql, const std::string& name) : db_(db), name_(name) {
    const int rc = sqlite3_prepare_v2(db, sql.c_str(), int(sql.size()), &stmt_, nullptr);
    if (rc != SQLITE_OK) throw Error(name_ + ": " + sqliteReason(db, rc) + " (in: " + sql + ")");
  }
  ~Statement() { sqlite3_finalize(stmt_); }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  // True while there is a row.
  bool step() {
    const int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    throw Error(name_ + ": " + sqliteReason(db_, rc) + " (in: " + sqlite3_sql(stmt_) + ")");
  }
  void reset() {
    sqlite3_reset(stmt_);
    sqlite3_clear_bindings(stmt_);
  }
  void check(int rc, const char* doing) {
    if (rc != SQLITE_OK) throw Error(name_ + ": " + doing + ": " + sqliteReason(db_, rc));
  }
  void bind(int i, std::int64_t v) { check(sqlite3_bind_int64(stmt_, i, v), "binding a value"); }
  void bind(int i, const std::string& s) {
    check(sqlite3_bind_text(stmt_, i, s.data(), int(s.size()), SQLITE_TRANSIENT), "binding a text");
  }
  void bindBlob(int i, const void* p, std::size_t n) {
    if (std::uint64_t(n) > kMaxMessageBytes) throw Error(name_ + ": a message of " + std::to_string(n) + " bytes");
    check(sqlite3_bind_blob64(stmt_, i, n ? p : "", sqlite3_uint64(n), SQLITE_STATIC), "binding a message");
  }

  bool isNull(int i) const { return sqlite3_column_type(stmt_, i) == SQLITE_NULL; }
  // Text of a column; NULL reads as "".
  std::string text(int i) const {
    const unsigned char* t = sqlite3_column_text(stmt_, i);
    return t ? std::string(reinterpret_cast<const char*>(t), std::size_t(sqlite3_column_bytes(stmt_, i))) : "";
  }
  // An integer column that must not be NULL; `what` names it in the error.
  std::int64_t integer(int i, const std::string& what) const {
    if (isNull(i)) throw Error(name_ + ": " + what + " is NULL");
    return sqlite3_column_int64(stmt_, i);
  }
  sqlite3_stmt* get() const { return stmt_; }

 private:
  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
  const std::string& name_;
};

void exec(sqlite3* db, const std::string& sql, const std::string& name) {
  Statement s(db, sql, name);
  while (s.step()) {
  }
}

struct Column {
  std::string name, type;
  int pk = 0;
};

}  // namespace

// ---- Reading ----

struct SqliteBag::Impl {
  std::string name;
  sqlite3* db = nullptr;
  int schema_version = 0;
  std::string ros_distro;
  std::map<std::int64_t, TopicInfo> topics;
  bool id_is_rowid = true;  // messages.id is the rowid (rosbag2's INTEGER PRIMARY KEY)
  sqlite3_blob* blob = nullptr;
  std::unique_ptr<Statement> data_by_id;  // when id is not the rowid
  std::vector<std::uint8_t> buffer;

  ~Impl() {
    data_by_id.reset();
    if (blob) sqlite3_blob_close(blob);
    sqlite3_close(db);
  }

  [[noreturn]] void fail(const std::string& why) const { throw Error(name + ": " + why); }

  void secure() {
    // Outside files: no writing the schema, no functions or triggers run from it.
    sqlite3_db_config(db, SQLITE_DBCONFIG_DEFENSIVE, 1, nullptr);
    sqlite3_db_config(db, SQLITE_DBCONFIG_TRUSTED_SCHEMA, 0, nullptr);
    sqlite3_extended_result_codes(db, 1);
  }

  bool tableExists(const std::string& table) const {
    Statement s(db, "SELECT sql FROM sqlite_master WHERE type = 'table' AND name = ?1", name);
    s.bind(1, table);
    return s.step();
  }

  std::string tableSql(const std::string& table) const {
    Statement s(db, "SELECT sql FROM sqlite_master WHERE type = 'table' AND name = ?1", name);
    s.bind(1, table);
    return s.step() ? s.text(0) : "";
  }

  std::vector<Column> columns(const std::string& table) const {
    Statement s(db, "PRAGMA table_xinfo(\"" + table + "\")", name);
    std::vector<Column> out;
    while (s.step()) {
      // A virtual generated column is computed on every read, from an expression the file chose.
      if (sqlite3_column_int(s.get(), 6) == 2) fail("table " + table + " has a generated column " + s.text(1));
      out.push_back({s.text(1), s.text(2), int(sqlite3_column_int(s.get(), 5))});
    }
    return out;
  }

  static bool has(const std::vector<Column>& cols, const std::string& column) {
    return std::any_of(cols.begin(), cols.end(), [&](const Column& c) { return c.name == column; });
  }

  // A table rosbag2 always has, with the columns we read.
  std::vector<Column> requireTable(const std::string& table, std::initializer_list<const char*> needed) const {
    if (!tableExists(table)) fail("no table " + table + " (not a rosbag2 SQLite bag)");
    std::vector<Column> cols = columns(table);
    for (const char* c : needed)
      if (!has(cols, c)) fail("table " + table + " has no column " + c);
    return cols;
  }

  void open() {
    secure();
    const std::vector<Column> topic_columns = requireTable("topics", {"id", "name", "type", "serialization_format"});
    readSchemaVersion(topic_columns);
    readTopics(topic_columns);
    readDefinitions();
    checkMessagesTable();
  }

  // rosbag2's rule: the schema table from version 3, else 2 when topics has QoS profiles, else 1.
  void readSchemaVersion(const std::vector<Column>& topic_columns) {
    if (!tableExists("schema")) {
      schema_version = has(topic_columns, "offered_qos_profiles") ? 2 : 1;
      return;
    }
    const std::vector<Column> cols = requireTable("schema", {"schema_version"});
    const bool distro = has(cols, "ros_distro");
    Statement s(db, std::string("SELECT schema_version") + (distro ? ", ros_distro" : "") + " FROM schema", name);
    if (!s.step()) fail("table schema is empty");
    const std::int64_t v = s.integer(0, "schema.schema_version");
    if (v < 1 || v > 1000) fail("schema version " + std::to_string(v) + " is not one of rosbag2's");
    schema_version = int(v);
    if (distro) ros_distro = s.text(1);
  }

  void readTopics(const std::vector<Column>& topic_columns) {
    const bool qos = has(topic_columns, "offered_qos_profiles");
    Statement s(db,
                std::string("SELECT id, name, type, serialization_format") + (qos ? ", offered_qos_profiles" : "") +
                    " FROM topics ORDER BY id",
                name);
    while (s.step()) {
      const std::int64_t id = s.integer(0, "topics.id");
      TopicInfo& t = topics[id];
      t.name = s.text(1);
      t.type = s.text(2);
      t.serialization_format = s.text(3);
      if (qos) t.offered_qos_profiles = s.text(4);
      if (t.name.empty() || t.type.empty()) fail("topic " + std::to_string(id) + " has no name or no type");
    }
  }

  // From schema version 4: one row per type; the first one wins, as in rosbag2.
  // A service's event topic (pkg/srv/Name_Event) finds the service's definition.
  void readDefinitions() {
    if (!tableExists("message_definitions")) return;
    requireTable("message_definitions", {"topic_type", "encoding", "encoded_message_definition"});
    Statement s(db, "SELECT topic_type, encoding, encoded_message_definition FROM message_definitions ORDER BY id",
                name);
    std::map<std::string, std::pair<std::string, std::string>> by_type;  // encoding, text
    while (s.step()) by_type.emplace(s.text(0), std::make_pair(s.text(1), s.text(2)));
    const std::string event = "_Event";
    for (auto& [id, t] : topics) {
      auto it = by_type.find(t.type);
      const bool is_event = t.type.find("/srv/") != std::string::npos && t.type.size() > event.size() &&
                            t.type.compare(t.type.size() - event.size(), event.size(), event) == 0;
      if (it == by_type.end() && is_event) it = by_type.find(t.type.substr(0, t.type.size() - event.size()));
      if (it == by_type.end()) continue;
      t.definition_encoding = it->second.first;
      t.definition = it->second.second;
    }
  }

  void checkMessagesTable() {
    const std::vector<Column> cols = requireTable("messages", {"id", "topic_id", "timestamp", "data"});
    // blob_open addresses rows by rowid: id must be its alias (INTEGER PRIMARY KEY, a rowid table).
    const auto pk_count = std::count_if(cols.begin(), cols.end(), [](const Column& c) { return c.pk > 0; });
    const auto id = std::find_if(cols.begin(), cols.end(), [](const Column& c) { return c.name == "id"; });
    std::string sql = tableSql("messages");
    std::transform(sql.begin(), sql.end(), sql.begin(), [](unsigned char c) { return char(std::toupper(c)); });
    id_is_rowid = pk_count == 1 && id->pk == 1 && id->type == "INTEGER" && sql.find("WITHOUT ROWID") == sql.npos;
  }

  const std::vector<std::uint8_t>& read(std::int64_t id, std::size_t limit) {
    if (!id_is_rowid) return readByStatement(id, limit);
    const int rc =
        blob ? sqlite3_blob_reopen(blob, id) : sqlite3_blob_open(db, "main", "messages", "data", id, 0, &blob);
    if (rc != SQLITE_OK) {
      const std::string reason = sqliteReason(db, rc);
      if (blob) sqlite3_blob_close(blob);  // a failed reopen leaves the handle unusable
      blob = nullptr;
      fail("message " + std::to_string(id) + ": " + reason);
    }
    const std::int64_t size = sqlite3_blob_bytes(blob);
    if (std::uint64_t(size) > kMaxMessageBytes)
      fail("message " + std::to_string(id) + " of " + std::to_string(size) + " bytes");
    const std::size_t n = std::min(std::size_t(size), limit);
    buffer.resize(n);
    const int read_rc = n ? sqlite3_blob_read(blob, buffer.data(), int(n), 0) : SQLITE_OK;
    if (read_rc != SQLITE_OK) fail("message " + std::to_string(id) + ": " + sqliteReason(db, read_rc));
    return buffer;
  }

  const std::vector<std::uint8_t>& readByStatement(std::int64_t id, std::size_t limit) {
    if (!data_by_id) data_by_id = std::make_unique<Statement>(db, "SELECT data FROM messages WHERE id = ?1", name);
    data_by_id->reset();
    data_by_id->bind(1, id);
    if (!data_by_id->step()) fail("no message " + std::to_string(id));
    if (data_by_id->isNull(0)) fail("message " + std::to_string(id) + " has no data (NULL)");
    const void* p = sqlite3_column_blob(data_by_id->get(), 0);
    const std::size_t size = std::size_t(sqlite3_column_bytes(data_by_id->get(), 0));
    buffer.assign(static_cast<const std::uint8_t*>(p), static_cast<const std::uint8_t*>(p) + std::min(size, limit));
    data_by_id->reset();
    return buffer;
  }
};

namespace {
// A path as a URI's path: '%', '?' and '#' escaped (RFC 3986, as sqlite3's URI parser reads it).
std::string uriEscaped(const std::string& path) {
  std::string out;
  for (const char c : path) {
    if (c == '%' || c == '?' || c == '#') {
      char buf[4];
      std::snprintf(buf, sizeof buf, "%%%02X", static_cast<unsigned char>(c));
      out += buf;
    } else {
      out += c;
    }
  }
  return out;
}
}  // namespace

SqliteBag::SqliteBag(const std::string& path) : impl_(std::make_unique<Impl>()) {
  impl_->name = path;
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) impl_->fail("no such file");
  // immutable=1: a recording is read, never changed, and no -shm / -wal file may
  // appear beside it (rosbag2 writes its .db3 in WAL mode, whose readers would
  // otherwise create both, even in a shared read-only dataset folder). What a
  // writer left in a -wal file it did not checkpoint is then not read.
  const std::string uri = "file:" + uriEscaped(path) + "?immutable=1";
  const int rc = sqlite3_open_v2(uri.c_str(), &impl_->db, SQLITE_OPEN_READONLY | SQLITE_OPEN_URI, nullptr);
  if (rc != SQLITE_OK) impl_->fail("cannot open: " + sqliteReason(impl_->db, rc));
  impl_->open();
}

SqliteBag::SqliteBag(const std::vector<std::uint8_t>& bytes, const std::string& name)
    : impl_(std::make_unique<Impl>()) {
  impl_->name = name;
  if (bytes.empty()) impl_->fail("empty: " + sqliteReason(nullptr, SQLITE_NOTADB));
  int rc = sqlite3_open_v2(":memory:", &impl_->db, SQLITE_OPEN_READWRITE, nullptr);
  if (rc != SQLITE_OK) impl_->fail("cannot open an in-memory database: " + sqliteReason(impl_->db, rc));
  // sqlite3_deserialize takes a buffer of its own allocator, freed when the database closes.
  auto* copy = static_cast<unsigned char*>(sqlite3_malloc64(bytes.size()));
  if (!copy) impl_->fail("out of memory for " + std::to_string(bytes.size()) + " bytes");
  std::memcpy(copy, bytes.data(), bytes.size());
  rc = sqlite3_deserialize(impl_->db, "main", copy, sqlite3_int64(bytes.size()), sqlite3_int64(bytes.size()),
                           SQLITE_DESERIALIZE_FREEONCLOSE | SQLITE_DESERIALIZE_READONLY);
  if (rc != SQLITE_OK) impl_->fail(sqliteReason(impl_->db, rc));
  impl_->open();
}

SqliteBag::~SqliteBag() = default;
SqliteBag::SqliteBag(SqliteBag&&) noexcept = default;

const std::string& SqliteBag::name() const { return impl_->name; }
int SqliteBag::schemaVersion() const { return impl_->schema_version; }
const std::string& SqliteBag::rosDistro() const { return impl_->ros_distro; }
const std::map<std::int64_t, TopicInfo>& SqliteBag::topics() const { return impl_->topics; }

std::vector<SqliteMessageRef> SqliteBag::messages() const {
  Statement s(impl_->db, "SELECT id, topic_id, timestamp FROM messages ORDER BY timestamp, id", impl_->name);
  std::vector<SqliteMessageRef> out;
  while (s.step()) {
    SqliteMessageRef m;
    m.id = s.integer(0, "messages.id");
    const std::string which = "message " + std::to_string(m.id);
    m.topic_id = s.integer(1, which + ": topic_id");
    m.timestamp = s.integer(2, which + ": timestamp");
    if (!impl_->topics.count(m.topic_id))
      impl_->fail(which + " has topic_id " + std::to_string(m.topic_id) + ", which is not in table topics");
    out.push_back(m);
  }
  return out;
}

const std::vector<std::uint8_t>& SqliteBag::read(std::int64_t id) {
  return impl_->read(id, std::size_t(kMaxMessageBytes));
}

const std::vector<std::uint8_t>& SqliteBag::readPrefix(std::int64_t id, std::size_t n) { return impl_->read(id, n); }

// ---- Writing ----

namespace {

// rosbag2 Jazzy's SqliteStorage::initialize(), statement for statement.
const char* const kCreateSchemaV4[] = {
    "CREATE TABLE schema(schema_version INTEGER PRIMARY KEY,ros_distro TEXT NOT NULL);",
    "CREATE TABLE metadata(id INTEGER PRIMARY KEY,metadata_version INTEGER NOT NULL,metadata TEXT NOT NULL);",
    "CREATE TABLE topics(id INTEGER PRIMARY KEY,name TEXT NOT NULL,type TEXT NOT NULL,"
    "serialization_format TEXT NOT NULL,offered_qos_profiles TEXT NOT NULL,type_description_hash TEXT NOT NULL);",
    "CREATE TABLE message_definitions(id INTEGER PRIMARY KEY,topic_type TEXT NOT NULL,encoding TEXT NOT NULL,"
    "encoded_message_definition TEXT NOT NULL,type_description_hash TEXT NOT NULL);",
    "CREATE TABLE messages(id INTEGER PRIMARY KEY,topic_id INTEGER NOT NULL,timestamp INTEGER NOT NULL, "
    "data BLOB NOT NULL);",
    "CREATE INDEX timestamp_idx ON messages (timestamp ASC);",
};
constexpr int kSchemaVersion = 4;

// The metadata table holds the content of `rosbag2_bagfile_information` (as
// rosbag2 stores it: without that key) and its version.
std::pair<int, std::string> metadataRow(const std::string& yaml, const std::string& name) {
  try {
    YAML::Node root = YAML::Load(yaml);
    YAML::Node info = root.IsMap() && root["rosbag2_bagfile_information"] ? root["rosbag2_bagfile_information"] : root;
    const int version = info.IsMap() && info["version"] ? info["version"].as<int>() : 9;
    YAML::Emitter out;
    out << info;
    return {version, out.c_str()};
  } catch (const YAML::Exception& e) {
    throw Error(name + ": the metadata to store is not YAML: " + e.what());
  }
}

}  // namespace

struct SqliteBagWriter::Impl {
  std::string path, tmp;
  sqlite3* db = nullptr;
  std::unique_ptr<Statement> insert_message;
  std::map<std::string, std::int64_t> topic_ids;  // by name
  std::map<std::int64_t, std::string> topic_types;
  bool closed = false;

  ~Impl() {
    insert_message.reset();
    sqlite3_close(db);
    if (!closed) {
      std::error_code ec;
      fs::remove(tmp, ec);
    }
  }
  [[noreturn]] void fail(const std::string& why) const { throw Error(path + ": " + why); }
  void check(int rc, const char* doing) const {
    if (rc != SQLITE_OK) fail(std::string(doing) + ": " + sqliteReason(db, rc));
  }
};

SqliteBagWriter::SqliteBagWriter(const std::string& path, const std::string& ros_distro)
    : impl_(std::make_unique<Impl>()) {
  Impl& w = *impl_;
  w.path = path;
  const fs::path dest(path);
  std::error_code ec;
  if (dest.has_parent_path() && !fs::is_directory(dest.parent_path(), ec))
    w.fail("folder " + dest.parent_path().string() + " does not exist");
  w.tmp = (dest.parent_path() / (".tmp-" + dest.filename().string())).string();
  fs::remove(w.tmp, ec);  // a stale one from a crashed run
  w.check(sqlite3_open_v2(w.tmp.c_str(), &w.db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, nullptr), "cannot create");
  // Written in one go and renamed at the end: no journal or fsync is needed for safety.
  exec(w.db, "PRAGMA journal_mode=OFF", path);
  exec(w.db, "PRAGMA synchronous=OFF", path);
  for (const char* sql : kCreateSchemaV4) exec(w.db, sql, path);
  Statement schema(w.db, "INSERT INTO schema (schema_version, ros_distro) VALUES (?, ?)", w.path);
  schema.bind(1, std::int64_t(kSchemaVersion));
  schema.bind(2, ros_distro);
  schema.step();
  exec(w.db, "BEGIN TRANSACTION", path);
  w.insert_message =
      std::make_unique<Statement>(w.db, "INSERT INTO messages (timestamp, topic_id, data) VALUES (?, ?, ?);", w.path);
}

SqliteBagWriter::~SqliteBagWriter() = default;

std::int64_t SqliteBagWriter::addTopic(const TopicInfo& topic) {
  Impl& w = *impl_;
  if (w.closed) w.fail("addTopic after close");
  if (topic.name.empty() || topic.type.empty()) w.fail("a topic needs a name and a type");
  if (auto it = w.topic_ids.find(topic.name); it != w.topic_ids.end()) {
    if (w.topic_types[it->second] != topic.type)
      w.fail("topic " + topic.name + " added as " + w.topic_types[it->second] + " and as " + topic.type);
    return it->second;
  }
  Statement insert(w.db,
                   "INSERT INTO topics (name, type, serialization_format, offered_qos_profiles, type_description_hash) "
                   "VALUES (?, ?, ?, ?, ?)",
                   w.path);
  insert.bind(1, topic.name);
  insert.bind(2, topic.type);
  insert.bind(3, topic.serialization_format.empty() ? std::string("cdr") : topic.serialization_format);
  insert.bind(4, topic.offered_qos_profiles);
  insert.bind(5, std::string());
  insert.step();
  const std::int64_t id = sqlite3_last_insert_rowid(w.db);
  const bool type_known =
      std::any_of(w.topic_types.begin(), w.topic_types.end(), [&](const auto& t) { return t.second == topic.type; });
  w.topic_ids[topic.name] = id;
  w.topic_types[id] = topic.type;
  if (type_known) return id;
  // One row per type, as rosbag2 writes: "unknown" encoding when there is no definition.
  Statement def(w.db,
                "INSERT INTO message_definitions (topic_type, encoding, encoded_message_definition, "
                "type_description_hash) VALUES (?, ?, ?, ?)",
                w.path);
  def.bind(1, topic.type);
  def.bind(2, !topic.definition_encoding.empty() ? topic.definition_encoding
              : topic.definition.empty()         ? "unknown"
                                                 : "ros2msg");
  def.bind(3, topic.definition);
  def.bind(4, std::string());
  def.step();
  return id;
}

void SqliteBagWriter::write(std::int64_t topic_id, std::int64_t timestamp_ns, const std::uint8_t* data,
                            std::size_t size) {
  Impl& w = *impl_;
  if (w.closed) w.fail("write after close");
  if (!w.topic_types.count(topic_id)) w.fail("write to topic id " + std::to_string(topic_id) + ", never added");
  Statement& s = *w.insert_message;
  s.bind(1, timestamp_ns);
  s.bind(2, topic_id);
  s.bindBlob(3, data, size);
  s.step();
  s.reset();
}

void SqliteBagWriter::close(const std::string& metadata_yaml) {
  Impl& w = *impl_;
  if (w.closed) return;
  if (!metadata_yaml.empty()) {
    const auto [version, text] = metadataRow(metadata_yaml, w.path);
    Statement s(w.db, "INSERT INTO metadata (metadata_version, metadata) VALUES (?, ?)", w.path);
    s.bind(1, std::int64_t(version));
    s.bind(2, text);
    s.step();
  }
  w.insert_message.reset();
  exec(w.db, "COMMIT", w.path);
  w.check(sqlite3_close(w.db), "cannot close");
  w.db = nullptr;
  std::error_code ec;
  fs::rename(w.tmp, w.path, ec);
  if (ec) w.fail("cannot move the written file into place: " + ec.message());
  w.closed = true;
}

}  // namespace vsgrasp::rosbag2
