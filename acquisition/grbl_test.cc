#include "acquisition/grbl.h"

#include <gtest/gtest.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>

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
  EXPECT_TRUE(serial.keep_dtr);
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

// The examples of GRBL 1.1's interface document.
TEST(Grbl, ParsesStatusReports) {
  const auto status = ParseGrblStatus("<Hold:0|MPos:1.000,2.500,-3.000,0,0,0|FS:600,0|Ov:100>");
  ASSERT_TRUE(status.has_value());
  EXPECT_EQ(status->state, "Hold:0");
  EXPECT_EQ(status->position, "MPos:1.000,2.500,-3.000,0,0,0");
  EXPECT_EQ(status->feed_mm_per_min, 600);
  EXPECT_EQ(status->free_blocks, -1);
  EXPECT_TRUE(status->IsStopped());
  const auto buffered = ParseGrblStatus("<Run|MPos:0.000,0.000,0.000|Bf:15,128|FS:500,8000>");
  ASSERT_TRUE(buffered.has_value());
  EXPECT_EQ(buffered->free_blocks, 15);
  EXPECT_EQ(buffered->free_rx_bytes, 128);
  EXPECT_FALSE(buffered->IsStopped());
  EXPECT_TRUE(ParseGrblStatus("<Idle|WPos:1.000,2.000,3.000|F:0>")->IsStopped());
  EXPECT_FALSE(ParseGrblStatus("<Hold:1|MPos:0,0,0>")->IsStopped());
  EXPECT_FALSE(ParseGrblStatus("Idle|MPos").has_value());
  EXPECT_EQ(ParseGrblReply("<Run|MPos:1.000,2.0").kind, GrblReply::Kind::kCutStatus);
  EXPECT_EQ(ParseGrblReply("<Run|MPos:1.0<Idle|MPos:0,0,0>").kind, GrblReply::Kind::kCutStatus);
  EXPECT_FALSE(ParseGrblStatus("<Run|MPos:1.000,2.0").has_value());
}

TEST(Grbl, ErrorAndAlarmNumbersAsGrblDocumentsThem) {
  EXPECT_NE(GrblErrorMessage(9).find("alarm"), std::string::npos);
  EXPECT_NE(GrblErrorMessage(11).find("per line"), std::string::npos);
  EXPECT_NE(GrblErrorMessage(22).find("feed rate"), std::string::npos);
  EXPECT_NE(GrblErrorMessage(25).find("repeated"), std::string::npos);
  EXPECT_NE(GrblAlarmMessage(2).find("soft limit"), std::string::npos);
  EXPECT_NE(GrblAlarmMessage(3).find("reset while in motion"), std::string::npos);
  EXPECT_EQ(GrblErrorMessage(99), "controller error 99");
}

// dtr=off on a pseudo-terminal: HUPCL cleared on the port (read back from
// the other end), and the link says the port has no DTR to raise.
TEST(Grbl, DtrOffClearsHupclAndSaysWhatItCannotDo) {
  int master = -1, slave = -1;
  char name[256] = {0};
  ASSERT_EQ(openpty(&master, &slave, name, nullptr, nullptr), 0);
  termios tty{};
  ASSERT_EQ(tcgetattr(slave, &tty), 0);
  tty.c_cflag |= HUPCL;
  ASSERT_EQ(tcsetattr(slave, TCSANOW, &tty), 0);
  {
    const auto link = OpenTransport(ParseRobotAddress(std::string("serial://") + name + "?dtr=off"));
    ASSERT_EQ(tcgetattr(slave, &tty), 0);
    EXPECT_EQ(tty.c_cflag & HUPCL, 0u);
    ASSERT_EQ(link->notes().size(), 1u);
    EXPECT_NE(link->notes()[0].find("no modem control lines"), std::string::npos);
  }
  tty.c_cflag |= HUPCL;
  ASSERT_EQ(tcsetattr(slave, TCSANOW, &tty), 0);
  {
    const auto link = OpenTransport(ParseRobotAddress(std::string("serial://") + name));
    ASSERT_EQ(tcgetattr(slave, &tty), 0);
    EXPECT_NE(tty.c_cflag & HUPCL, 0u);  // dtr=on leaves it
    EXPECT_TRUE(link->notes().empty());
  }
  EXPECT_THROW(OpenTransport(ParseRobotAddress("serial:///dev/null?dtr=off")), Error);
  close(master);
  close(slave);
}

}  // namespace
}  // namespace brushlab
