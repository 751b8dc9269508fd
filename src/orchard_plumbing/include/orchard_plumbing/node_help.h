// --help for a node shell: prints what the node does and where its parameters live, before
// ros::init (which would wait for a master).
#pragma once

#include <cstdio>
#include <cstring>

namespace orchard_plumbing
{
// True (after printing usage) when argv holds -h or --help: main returns 0 then.
inline bool printHelp(int argc, char** argv, const char* name, const char* description)
{
  for (int i = 1; i < argc; ++i)
  {
    if (std::strcmp(argv[i], "-h") == 0 || std::strcmp(argv[i], "--help") == 0)
    {
      std::printf("usage: %s [-h] [ROS remappings and __name:=...]\n\n%s\n", name, description);
      return true;
    }
  }
  return false;
}
}  // namespace orchard_plumbing
