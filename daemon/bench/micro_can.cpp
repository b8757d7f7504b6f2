// Micro-benchmarks of the CAN path: frame codecs, odometry update, the master's frame handler.
#include <benchmark/benchmark.h>

#include "drivers/base/clock.h"
#include "drivers/can/candump.h"
#include "drivers/can/in_process_bus.h"
#include "drivers/motor/canopen_frames.h"
#include "drivers/motor/diff_drive_master.h"
#include "drivers/motor/odometry.h"

namespace omninav::bench {
namespace {

void BM_SdoEncodeDecode(benchmark::State& state) {
  motor::SdoMessage m;
  m.kind = motor::SdoMessage::Kind::kDownloadRequest;
  m.index = 0x6083;
  m.value = 12345;
  m.size = 4;
  for (auto _ : state) {
    can_frame f = motor::EncodeSdo(1, m);
    benchmark::DoNotOptimize(motor::DecodeSdoRequest(f));
  }
}
BENCHMARK(BM_SdoEncodeDecode);

void BM_OdometryUpdate(benchmark::State& state) {
  motor::OdometryIntegrator odo{motor::WheelGeometry{}};
  int64_t t = 0;
  int32_t l = 0, r = 0;
  for (auto _ : state) {
    t += 10'000'000;
    l += 30;
    r -= 25;
    odo.update(Timestamp{t}, l, r);
  }
  benchmark::DoNotOptimize(odo.odometry().x_m);
}
BENCHMARK(BM_OdometryUpdate);

void BM_MasterOnFrameTpdo2(benchmark::State& state) {
  SimClock clock;
  can::InProcessCanNetwork net(clock);
  auto bus = net.connect("master");
  motor::DiffDriveMaster master(*bus, motor::DiffDriveOptions{});
  (void)master.start();
  can::CanFrameEvent ev;
  ev.frame.can_id = 0x281;
  ev.frame.len = 8;
  for (auto _ : state) {
    ev.timestamp += Duration{1000};
    master.on_frame(ev);
  }
}
BENCHMARK(BM_MasterOnFrameTpdo2);

void BM_CandumpFormatParse(benchmark::State& state) {
  const uint8_t d[] = {0x0F, 0, 0x10, 0x27, 0, 0};
  can::CanFrameEvent ev{can::MakeFrame(0x201, d, 6), Timestamp{1'700'000'000'000'000'000}};
  for (auto _ : state) {
    auto r = can::ParseCandumpLine(can::FormatCandumpLine(ev, "vcan0"));
    benchmark::DoNotOptimize(r.ok());
  }
}
BENCHMARK(BM_CandumpFormatParse);

}  // namespace
}  // namespace omninav::bench
