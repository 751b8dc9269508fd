// Files that are never left half-written, for the C++ side (atomic_io.py's rules): the bytes go to
// a temp file in the target's folder, every write and the fsync checked, then renamed over the
// target. A target that is not a regular file (a device, a FIFO, a folder, a symbolic link) is
// refused before anything is written; on any failure the temp file is removed and the old target
// kept. POSIX, ROS-free, header-only.
#pragma once

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

namespace orchard_plumbing
{
/// "" when path is absent or a regular file (not a link), else why it cannot be an output.
inline std::string outputTargetProblem(const std::string& path)
{
  struct stat st;
  if (::lstat(path.c_str(), &st) != 0)
    return errno == ENOENT ? "" : std::string("cannot inspect it: ") + std::strerror(errno);
  if (S_ISREG(st.st_mode))
    return "";
  if (S_ISLNK(st.st_mode))
    return "it is a symbolic link; an output must be a regular file or absent";
  if (S_ISDIR(st.st_mode))
    return "it is a directory; an output must be a regular file or absent";
  if (S_ISCHR(st.st_mode) || S_ISBLK(st.st_mode))
    return "it is a device; an output must be a regular file or absent";
  return "it is not a regular file; an output must be a regular file or absent";
}

/// Writes bytes to path atomically. false and *error ("PATH: reason") when it could not.
inline bool writeFileAtomic(const std::string& path, const std::string& bytes, std::string* error)
{
  auto fail = [&](const std::string& why) {
    if (error)
      *error = path + ": " + why;
    return false;
  };
  const std::string problem = outputTargetProblem(path);
  if (!problem.empty())
    return fail("refusing to write it: " + problem);
  const std::size_t slash = path.find_last_of('/');
  const std::string folder = slash == std::string::npos ? "." : path.substr(0, slash + 1);
  const std::string name = slash == std::string::npos ? path : path.substr(slash + 1);
  std::vector<char> tmp(folder.begin(), folder.end());
  const std::string pattern = (slash == std::string::npos ? "./" : "") + std::string(".tmp-XXXXXX-") + name;
  tmp.insert(tmp.end(), pattern.begin(), pattern.end());
  tmp.push_back('\0');
  const int fd = ::mkstemps(tmp.data(), static_cast<int>(name.size() + 1));
  if (fd < 0)
    return fail(std::string("cannot create a temp file beside it: ") + std::strerror(errno));
  const std::string tmp_path(tmp.data());
  auto abandon = [&](const std::string& what) {
    const std::string why = what + ": " + std::strerror(errno);
    ::close(fd);
    ::unlink(tmp_path.c_str());
    return fail(why);
  };
  std::size_t done = 0;
  while (done < bytes.size())
  {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0)
    {
      if (errno == EINTR)
        continue;
      return abandon("write failed after " + std::to_string(done) + " bytes");
    }
    done += static_cast<std::size_t>(n);
  }
  if (::fchmod(fd, 0644) != 0 || ::fsync(fd) != 0)
    return abandon("fsync failed");
  if (::close(fd) != 0)
  {
    const std::string why = std::string("close failed: ") + std::strerror(errno);
    ::unlink(tmp_path.c_str());
    return fail(why);
  }
  if (std::rename(tmp_path.c_str(), path.c_str()) != 0)
  {
    const std::string why = std::string("rename failed: ") + std::strerror(errno);
    ::unlink(tmp_path.c_str());
    return fail(why);
  }
  return true;
}

}  // namespace orchard_plumbing
