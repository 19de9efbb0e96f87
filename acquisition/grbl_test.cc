#include "acquisition/grbl.h"

#include <gtest/gtest.h>

#include "datasets/error.h"

namespace brushlab {
namespace {

TEST(Grbl, ParsesAddresses) {
  RobotAddress tcp = ParseRobotAddress("tcp://127.0.0.1:23000");
  EXPECT_EQ(tcp.kind, RobotAddress::Kind::kTcp);
  EXPECT_EQ(tcp.host, "127.0.0.1");
  EXPECT_EQ(tcp.port, 23000);
  EXPECT_EQ(ParseRobotAddress("tcp://[::1]:5").host, "::1");
  RobotAddress serial = ParseRobotAddress("serial:///dev/ttyACM0?baud=230400&dtr=off");
  EXPECT_EQ(serial.kind, RobotAddress::Kind::kSerial);
  EXPECT_EQ(serial.device, "/dev/ttyACM0");
  EXPECT_TRUE(serial.keep_dtr_low);
  EXPECT_THROW(ParseRobotAddress("serial:///dev/ttyACM0?baud=250001"), Error);
  EXPECT_EQ(ParseRobotAddress("serial:///dev/ttyUSB0").baud, 115200);
  for (const char* bad : {"tcp://host", "tcp://host:0", "tcp://host:99999", "http://h:1",
                          "serial://dev/tty", "serial:///dev/tty?speed=9600", "robot"}) {
    EXPECT_THROW(ParseRobotAddress(bad), Error) << bad;
  }
}

TEST(Grbl, ClassifiesReplies) {
  EXPECT_EQ(ParseGrblReply("ok").kind, GrblReply::Kind::kOk);
  GrblReply error = ParseGrblReply("error:15");
  EXPECT_EQ(error.kind, GrblReply::Kind::kError);
  EXPECT_EQ(error.code, 15);
  GrblReply alarm = ParseGrblReply("ALARM:2");
  EXPECT_EQ(alarm.kind, GrblReply::Kind::kAlarm);
  EXPECT_EQ(alarm.code, 2);
  EXPECT_EQ(ParseGrblReply("Grbl 1.1h ['$' for help]").kind, GrblReply::Kind::kWelcome);
  EXPECT_EQ(ParseGrblReply("GrblHAL 1.1f ['$' or '$HELP' for help]").kind,
            GrblReply::Kind::kWelcome);
  EXPECT_EQ(ParseGrblReply("[MSG:Pgm End]").kind, GrblReply::Kind::kMessage);
  EXPECT_EQ(ParseGrblReply("<Idle|MPos:0.000,0.000,0.000|FS:0,0>").kind,
            GrblReply::Kind::kStatus);
  EXPECT_EQ(ParseGrblReply("hello").kind, GrblReply::Kind::kOther);
  EXPECT_EQ(ParseGrblReply("error:x").kind, GrblReply::Kind::kOther);
  EXPECT_NE(GrblErrorMessage(15).find("travel"), std::string::npos);
}

TEST(Grbl, ParsesStatusReports) {
  const auto status = ParseGrblStatus("<Hold:0|MPos:1.000,2.500,-3.000,0,0,0|FS:600,0|Ov:100>");
  ASSERT_TRUE(status.has_value());
  EXPECT_EQ(status->state, "Hold:0");
  EXPECT_EQ(status->position, "MPos:1.000,2.500,-3.000,0,0,0");
  EXPECT_FALSE(ParseGrblStatus("Idle|MPos").has_value());
}

}  // namespace
}  // namespace brushlab
