#include "storage/keypoint_reader.h"

#include "storage/blob_codec.h"

namespace omninav::storage {

Result<KeypointReader> KeypointReader::Create(MapStore& store) {
  auto st = store.db().Prepare(
      "SELECT feature_count, keypoint_stride_bytes, keypoints FROM nodes WHERE id = ?1");
  if (!st) return st.take_status();
  return KeypointReader(std::move(*st));
}

Result<std::vector<Feature>> KeypointReader::Read(int64_t node_id) {
  st_.Reset();
  const std::string what = "node " + std::to_string(node_id);
  if (Status s = st_.BindInt(1, node_id); !s.ok()) return s;
  auto row = st_.Step();
  Result<std::vector<Feature>> out = Status(ENOENT, what + " not found");
  if (!row)
    out = row.take_status();
  else if (*row)
    out = DecodeKeypoints(st_.ColumnBlob(2), st_.ColumnInt(0), st_.ColumnInt(1), what);
  st_.Reset();  // ends the read transaction; the decoded copy owns its data
  return out;
}

}  // namespace omninav::storage
