#include "drivers/motor/canopen_frames.h"

#include <gtest/gtest.h>

#include <cstring>

namespace omninav::motor {
namespace {

TEST(Cia402, StatuswordDecodingFollowsTheStandardMasks) {
  EXPECT_EQ(DecodeStatusword(0x0000), PowerState::kNotReadyToSwitchOn);
  EXPECT_EQ(DecodeStatusword(0x0250), PowerState::kSwitchOnDisabled);
  EXPECT_EQ(DecodeStatusword(0x0231), PowerState::kReadyToSwitchOn);
  EXPECT_EQ(DecodeStatusword(0x0233), PowerState::kSwitchedOn);
  EXPECT_EQ(DecodeStatusword(0x0637), PowerState::kOperationEnabled);
  EXPECT_EQ(DecodeStatusword(0x0217), PowerState::kQuickStopActive);
  EXPECT_EQ(DecodeStatusword(0x021F), PowerState::kFaultReactionActive);
  EXPECT_EQ(DecodeStatusword(0x0218), PowerState::kFault);
}

TEST(CanopenFrames, NmtHeartbeatSyncEmcy) {
  can_frame f = EncodeNmt(NmtCommand::kResetNode, 5);
  EXPECT_EQ(f.can_id, 0x000u);
  EXPECT_EQ(f.len, 2);
  EXPECT_EQ(f.data[0], 0x81);
  EXPECT_EQ(f.data[1], 5);
  f = EncodeHeartbeat(0x7F, NmtState::kOperational);
  EXPECT_EQ(f.can_id, 0x77Fu);
  EXPECT_EQ(f.data[0], 0x05);
  EXPECT_EQ(EncodeSync().can_id, 0x080u);
  EXPECT_EQ(EncodeSync().len, 0);
  f = EncodeEmcy(2, 0x8130, 0x11);
  EXPECT_EQ(f.can_id, 0x082u);
  auto e = DecodeEmcy(f);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->error_code, 0x8130);
  EXPECT_EQ(e->error_register, 0x11);
  f.len = 7;
  EXPECT_FALSE(DecodeEmcy(f));
}

TEST(CanopenFrames, ExpeditedSdoRoundTrips) {
  for (uint8_t size : {1, 2, 4}) {
    SdoMessage w;
    w.kind = SdoMessage::Kind::kDownloadRequest;
    w.index = 0x6083;
    w.sub = 0;
    w.value = 0x12345678u & (size == 4 ? 0xFFFFFFFFu : (1u << (8 * size)) - 1);
    w.size = size;
    can_frame f = EncodeSdo(3, w);
    EXPECT_EQ(f.can_id, 0x603u);
    EXPECT_EQ(f.len, 8);
    auto back = DecodeSdoRequest(f);
    ASSERT_TRUE(back);
    EXPECT_EQ(back->kind, SdoMessage::Kind::kDownloadRequest);
    EXPECT_EQ(back->index, 0x6083);
    EXPECT_EQ(back->size, size);
    EXPECT_EQ(back->value, w.value);
  }
  // Bytes as CiA 301 writes them: 0x2B = download, expedited, 2 bytes.
  SdoMessage w;
  w.kind = SdoMessage::Kind::kDownloadRequest;
  w.index = 0x1017;
  w.value = 100;
  w.size = 2;
  can_frame f = EncodeSdo(1, w);
  const uint8_t want[8] = {0x2B, 0x17, 0x10, 0x00, 0x64, 0x00, 0x00, 0x00};
  EXPECT_EQ(std::memcmp(f.data, want, 8), 0);

  SdoMessage r;
  r.kind = SdoMessage::Kind::kUploadResponse;
  r.index = 0x1000;
  r.value = 0x00020192;
  r.size = 4;
  f = EncodeSdo(1, r);
  EXPECT_EQ(f.can_id, 0x581u);
  EXPECT_EQ(f.data[0], 0x43);
  auto back = DecodeSdoResponse(f);
  ASSERT_TRUE(back);
  EXPECT_EQ(back->kind, SdoMessage::Kind::kUploadResponse);
  EXPECT_EQ(back->value, 0x00020192u);

  SdoMessage a;
  a.kind = SdoMessage::Kind::kAbort;
  a.index = 0x2000;
  a.sub = 1;
  a.value = sdo_abort::kUnknownObject;
  f = EncodeSdo(1, a);
  f.can_id = 0x581;
  back = DecodeSdoResponse(f);
  ASSERT_TRUE(back);
  EXPECT_EQ(back->kind, SdoMessage::Kind::kAbort);
  EXPECT_EQ(back->value, 0x06020000u);
}

TEST(CanopenFrames, GarbageSdoIsRejected) {
  can_frame f{};
  f.can_id = 0x581;
  f.len = 7;
  f.data[0] = 0x60;
  EXPECT_FALSE(DecodeSdoResponse(f));  // short
  f.len = 8;
  f.data[0] = 0x41;  // segmented upload initiate: not supported
  EXPECT_FALSE(DecodeSdoResponse(f));
  f.data[0] = 0xE0;  // scs 7: no such thing
  EXPECT_FALSE(DecodeSdoResponse(f));
  f.data[0] = 0x61;  // download response with reserved bits set
  EXPECT_FALSE(DecodeSdoResponse(f));
  f.data[0] = 0x22;  // request side: expedited download, size not indicated -> 4 bytes
  auto m = DecodeSdoRequest(f);
  ASSERT_TRUE(m);
  EXPECT_EQ(m->size, 4);
  f.data[0] = 0x20;  // segmented download
  EXPECT_FALSE(DecodeSdoRequest(f));
  f.can_id |= CAN_RTR_FLAG;
  f.data[0] = 0x40;
  EXPECT_FALSE(DecodeSdoRequest(f));
}

}  // namespace
}  // namespace omninav::motor
