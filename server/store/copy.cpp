#include "server/store/copy.h"

#include "server/store/store.h"

namespace qprio::store {

namespace {

class CountingSink final : public RowSink {
 public:
  CountingSink(RowSink& inner, CopyReport& report) : inner_(inner), report_(report) {}
  void row(const TableSpec& table, Row row) override {
    ++report_.rows[std::string(table.name)];
    inner_.row(table, std::move(row));
  }

 private:
  RowSink& inner_;
  CopyReport& report_;
};

}  // namespace

CopyReport copy_database(const std::string& from, const std::string& to) {
  if (from == to) throw StoreError(StoreErrorKind::invalid_argument, "the source and the destination are the same database");
  const auto source = open_store(from);
  const auto destination = open_store(to);
  CopyReport report;
  for (const TableSpec& table : copied_tables()) report.rows[std::string(table.name)] = 0;
  const auto import = destination->import_rows();
  CountingSink counting(*import, report);
  source->export_rows(counting);
  import->commit();
  return report;
}

}  // namespace qprio::store
