// ParamReader on a fixed set of values: strict types, ranges, defaults kept, unknown keys named.
#include <gtest/gtest.h>

#include "orchard_plumbing/params.h"

namespace orchard_plumbing
{
namespace
{
std::map<std::string, XmlRpc::XmlRpcValue> values()
{
  std::map<std::string, XmlRpc::XmlRpcValue> v;
  v["flag"] = XmlRpc::XmlRpcValue(true);
  v["count"] = XmlRpc::XmlRpcValue(7);
  v["ratio"] = XmlRpc::XmlRpcValue(2);  // an int for a double
  v["name"] = XmlRpc::XmlRpcValue(std::string("auto"));
  v["sensor/hit"] = XmlRpc::XmlRpcValue(0.7);
  return v;
}
}  // namespace

TEST(ParamReader, ReadsPresentKeysAndKeepsDefaults)
{
  ParamReader in(values());
  bool flag = false;
  int count = 1;
  double ratio = 0.5, absent = 4.5, hit = 0.0;
  std::size_t cells = 3;
  std::string name = "bbox";
  EXPECT_TRUE(in.read("flag", &flag));
  EXPECT_TRUE(in.read("count", &count, 1, 10));
  EXPECT_TRUE(in.read("ratio", &ratio));
  EXPECT_TRUE(in.read("name", &name));
  EXPECT_FALSE(in.read("absent", &absent));
  EXPECT_FALSE(in.read("cells", &cells));
  EXPECT_TRUE(in.scope("sensor").read("hit", &hit));
  EXPECT_TRUE(flag);
  EXPECT_EQ(count, 7);
  EXPECT_EQ(ratio, 2.0);
  EXPECT_EQ(name, "auto");
  EXPECT_EQ(absent, 4.5);
  EXPECT_EQ(cells, 3u);
  EXPECT_EQ(hit, 0.7);
  EXPECT_NO_THROW(in.refuseUnknown());
}

TEST(ParamReader, TypesAreStrict)
{
  ParamReader in(values());
  bool b = false;
  int i = 0;
  double d = 0.0;
  std::string s;
  EXPECT_THROW(in.read("count", &b), ParamError);
  EXPECT_THROW(in.read("flag", &i), ParamError);
  EXPECT_THROW(in.read("sensor/hit", &i), ParamError);
  EXPECT_THROW(in.read("name", &d), ParamError);
  EXPECT_THROW(in.read("ratio", &s), ParamError);
}

TEST(ParamReader, RangesAreChecked)
{
  ParamReader in(values());
  int count = 1;
  double ratio = 0.0;
  std::size_t n = 0;
  try
  {
    in.read("count", &count, 1, 5);
    FAIL() << "7 accepted in [1, 5]";
  }
  catch (const ParamError& e)
  {
    EXPECT_EQ(e.key(), "count");
    EXPECT_NE(std::string(e.what()).find("outside"), std::string::npos) << e.what();
  }
  EXPECT_EQ(count, 1);
  EXPECT_THROW(in.read("ratio", &ratio, 0.0, 1.0), ParamError);
  EXPECT_THROW(in.read("count", &n, 10), ParamError);
}

TEST(ParamReader, UnknownKeyIsNamed)
{
  ParamReader in(values());
  bool flag;
  in.read("flag", &flag);
  in.allow("count");
  in.allow("ratio");
  in.allow("name");
  try
  {
    in.refuseUnknown();
    FAIL() << "sensor/hit was never read";
  }
  catch (const ParamError& e)
  {
    EXPECT_EQ(e.key(), "sensor/hit");
    EXPECT_NE(std::string(e.what()).find("unknown"), std::string::npos) << e.what();
  }
  in.scope("sensor").allow("hit");
  EXPECT_NO_THROW(in.refuseUnknown());
}

}  // namespace orchard_plumbing
