// SPELEO_DDS_LOG sets Fast DDS's log verbosity; a value it does not know is refused naming the variable.
#include <cstdlib>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>
#include <fastdds/dds/log/Log.hpp>

#include "speleo/qos/profiles.hpp"

namespace {

using eprosima::fastdds::dds::Log;

TEST(DdsLogVerbosity, TheEnvironmentSetsFastDdsVerbosityAndRefusesUnknownValues) {
  const Log::Kind before = Log::GetVerbosity();
  for (const auto& [value, kind] :
       {std::pair{"warning", Log::Kind::Warning}, std::pair{"info", Log::Kind::Info},
        std::pair{"error", Log::Kind::Error}}) {
    ASSERT_EQ(setenv("SPELEO_DDS_LOG", value, 1), 0);
    speleo::qos::apply_dds_log_verbosity();
    EXPECT_EQ(Log::GetVerbosity(), kind) << value;
  }
  ASSERT_EQ(setenv("SPELEO_DDS_LOG", "loud", 1), 0);
  try {
    speleo::qos::apply_dds_log_verbosity();
    ADD_FAILURE() << "'loud' was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("SPELEO_DDS_LOG"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("loud"), std::string::npos) << e.what();
  }
  EXPECT_EQ(Log::GetVerbosity(), Log::Kind::Error);  // a refused value changes nothing
  ASSERT_EQ(unsetenv("SPELEO_DDS_LOG"), 0);
  Log::SetVerbosity(Log::Kind::Warning);
  speleo::qos::apply_dds_log_verbosity();  // unset: left as it is
  EXPECT_EQ(Log::GetVerbosity(), Log::Kind::Warning);
  Log::SetVerbosity(before);
}

}  // namespace
