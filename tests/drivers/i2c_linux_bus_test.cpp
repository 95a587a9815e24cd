// LinuxI2cBus against this machine's real kernel interfaces. There is no I2C
// adapter here, so these exercise the failure paths a user meets first.
#include <gtest/gtest.h>
#include <linux/i2c.h>

#include <cerrno>
#include <filesystem>
#include <string>

#include "i2c/linux_i2c_bus.hpp"

namespace omega {
namespace {

std::string open_error(const std::string& path) {
  try {
    LinuxI2cBus bus(path);
  } catch (const I2cOpenError& e) {
    return e.what();
  }
  return {};
}

TEST(LinuxI2cBus, MissingDeviceNodeNamesTheNodeAndTheFix) {
  const std::string path = "/dev/i2c-250";
  ASSERT_FALSE(std::filesystem::exists(path)) << "this test needs " << path << " to be absent";
  const std::string message = open_error(path);
  ASSERT_FALSE(message.empty()) << "opening a missing node must throw I2cOpenError";
  EXPECT_NE(message.find("/dev/i2c-250"), std::string::npos) << message;
  EXPECT_NE(message.find("No such file or directory"), std::string::npos) << message;
  EXPECT_NE(message.find("dtparam=i2c_arm=on"), std::string::npos) << message;
  EXPECT_NE(message.find("/boot/firmware/config.txt"), std::string::npos) << message;
  EXPECT_NE(message.find("i2c-dev"), std::string::npos) << message;
  EXPECT_NE(message.find("ls /dev/i2c-*"), std::string::npos) << message;
}

TEST(LinuxI2cBus, ANodeThatIsNotAnAdapterIsRejectedAtOpen) {
  const std::string message = open_error("/dev/null");
  ASSERT_FALSE(message.empty());
  EXPECT_NE(message.find("/dev/null is not an I2C adapter"), std::string::npos) << message;
  EXPECT_NE(message.find("I2C_FUNCS"), std::string::npos) << message;
  EXPECT_NE(message.find("i2cdetect -l"), std::string::npos) << message;
}

TEST(LinuxI2cBus, PermissionDeniedPointsAtGroupI2c) {
  // Built directly: the tests may run as root, where open(2) never says EACCES.
  const std::string message = describe_i2c_open_failure("/dev/i2c-1", EACCES);
  EXPECT_NE(message.find("/dev/i2c-1"), std::string::npos) << message;
  EXPECT_NE(message.find("Permission denied"), std::string::npos) << message;
  EXPECT_NE(message.find("group i2c"), std::string::npos) << message;
  EXPECT_NE(message.find("usermod -aG i2c"), std::string::npos) << message;
}

TEST(LinuxI2cBus, SmbusOnlyAdapterSuchAsI2cStubIsAccepted) {
  // i2c-stub advertises SMBus emulation without plain I2C transfers.
  const unsigned long stub = I2C_FUNC_SMBUS_EMUL;
  EXPECT_EQ(stub & I2C_FUNC_I2C, 0u);
  EXPECT_EQ(describe_missing_i2c_functions(stub), "");
}

TEST(LinuxI2cBus, MissingBlockReadIsNamed) {
  const unsigned long byte_only = I2C_FUNC_SMBUS_BYTE_DATA | I2C_FUNC_I2C;
  const std::string missing = describe_missing_i2c_functions(byte_only);
  EXPECT_NE(missing.find("I2C block read"), std::string::npos) << missing;
  EXPECT_NE(missing.find("I2C_FUNC_SMBUS_READ_I2C_BLOCK"), std::string::npos) << missing;
  EXPECT_EQ(missing.find("byte data"), std::string::npos) << missing;
  const std::string none = describe_missing_i2c_functions(0);
  EXPECT_NE(none.find("SMBus read byte data"), std::string::npos);
  EXPECT_NE(none.find("SMBus write byte data"), std::string::npos);
}

TEST(LinuxI2cBus, ErrnoMapsToTypedStatus) {
  EXPECT_EQ(i2c_status_from_errno(ENXIO), I2cStatus::kNack);
  EXPECT_EQ(i2c_status_from_errno(EREMOTEIO), I2cStatus::kNack);  // bcm2835's NACK
  EXPECT_EQ(i2c_status_from_errno(ETIMEDOUT), I2cStatus::kTimeout);
  EXPECT_EQ(i2c_status_from_errno(EAGAIN), I2cStatus::kTimeout);
  EXPECT_EQ(i2c_status_from_errno(EOPNOTSUPP), I2cStatus::kUnsupported);
  EXPECT_EQ(i2c_status_from_errno(EINVAL), I2cStatus::kInvalidArgument);
  EXPECT_EQ(i2c_status_from_errno(EIO), I2cStatus::kBusError);
  EXPECT_EQ(i2c_status_from_errno(EPROTO), I2cStatus::kBusError);
  EXPECT_EQ(i2c_status_from_errno(EBUSY), I2cStatus::kBusError);
  EXPECT_EQ(i2c_status_from_errno(0), I2cStatus::kOk);
}

}  // namespace
}  // namespace omega
