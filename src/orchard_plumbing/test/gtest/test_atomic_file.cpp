// writeFileAtomic: whole files or none, the old target kept on a failed write, devices, folders
// and links refused before anything is written.
#include <dirent.h>
#include <signal.h>
#include <sys/resource.h>
#include <unistd.h>

#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "orchard_plumbing/atomic_file.h"

namespace orchard_plumbing
{
namespace
{
std::string readAll(const std::string& path)
{
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::size_t filesIn(const std::string& folder)
{
  std::size_t n = 0;
  if (DIR* dir = ::opendir(folder.c_str()))
  {
    while (const dirent* entry = ::readdir(dir))
      n += std::string(entry->d_name) != "." && std::string(entry->d_name) != "..";
    ::closedir(dir);
  }
  return n;
}
// A folder of the test's own under the temp dir, and the map file in it.
std::string mapInFolder(const std::string& name, std::string* folder)
{
  *folder = testing::TempDir() + name;
  ::mkdir(folder->c_str(), 0755);
  return *folder + "/map.bt";
}
}  // namespace

TEST(AtomicFile, WritesAndReplacesWhole)
{
  std::string folder;
  const std::string path = mapInFolder("atomic_file_ok", &folder);
  std::string error;
  ASSERT_TRUE(writeFileAtomic(path, "first", &error)) << error;
  ASSERT_TRUE(writeFileAtomic(path, std::string(100000, 'x'), &error)) << error;
  EXPECT_EQ(readAll(path), std::string(100000, 'x'));
  EXPECT_EQ(filesIn(folder), 1u);   // no temp file left
}

TEST(AtomicFile, RefusesDevicesFoldersAndLinks)
{
  std::string error;
  EXPECT_FALSE(writeFileAtomic("/dev/null", "x", &error));
  EXPECT_NE(error.find("it is a device"), std::string::npos) << error;
  EXPECT_FALSE(writeFileAtomic(testing::TempDir(), "x", &error));
  EXPECT_NE(error.find("it is a directory"), std::string::npos) << error;
  const std::string link = testing::TempDir() + "atomic_file_link.bt";
  ::unlink(link.c_str());
  ASSERT_EQ(::symlink("/tmp/elsewhere.bt", link.c_str()), 0);
  EXPECT_FALSE(writeFileAtomic(link, "x", &error));
  EXPECT_NE(error.find("symbolic link"), std::string::npos) << error;
  ::unlink(link.c_str());
}

TEST(AtomicFile, AFailedWriteKeepsTheOldFileAndLeavesNoTemp)
{
  std::string folder;
  const std::string path = mapInFolder("atomic_file_full", &folder);
  std::string error;
  ASSERT_TRUE(writeFileAtomic(path, "the good map", &error)) << error;
  // A file size limit stands in for a full disk: write() fails with EFBIG past 4 kB.
  struct rlimit old_limit;
  ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &old_limit), 0);
  ::signal(SIGXFSZ, SIG_IGN);
  struct rlimit small = old_limit;
  small.rlim_cur = 4096;
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &small), 0);
  const bool ok = writeFileAtomic(path, std::string(1 << 20, 'y'), &error);
  ::setrlimit(RLIMIT_FSIZE, &old_limit);
  ::signal(SIGXFSZ, SIG_DFL);
  EXPECT_FALSE(ok);
  EXPECT_EQ(error.find(path + ": write failed after 4096 bytes"), 0u) << error;
  EXPECT_EQ(readAll(path), "the good map");
  EXPECT_EQ(filesIn(folder), 1u);
}

}  // namespace orchard_plumbing
