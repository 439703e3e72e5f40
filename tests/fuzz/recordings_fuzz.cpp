// The recorded-data readers (codegen/src/recordings/) on arbitrary bytes. The first byte chooses
// the reader: the sensor log, the markers (CSV or TRC) or the force log.
#include <sstream>

#include "fuzz_main.hpp"
#include "proprio/codegen/recordings.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  using namespace proprio::codegen;
  const unsigned reader = data[0] % 4;
  return fuzz_one(data + 1, size - 1, [reader](const std::string& text) {
    std::istringstream in(text);
    if (reader == 3) {
      (void)parse_markers_trc(in, "fuzz.trc");
      return;
    }
    const CsvTable table = parse_csv_table(in, "fuzz.csv");
    if (reader == 0) {
      RobotSpec robot;  // two IMUs and a chamber, as the sensor-log seeds
      robot.sensors.imus = {ImuSpec{"base", Eigen::Vector3d::Zero()}, ImuSpec{"tip", Eigen::Vector3d::Zero()}};
      robot.actuation = {ChamberSpec{"c0", {}}};
      (void)sensor_log_from_table(table, robot);
    } else if (reader == 1) {
      (void)markers_from_table(table);
    } else {
      (void)force_log_from_table(table);
    }
  });
}
