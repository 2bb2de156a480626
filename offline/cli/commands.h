// Sub-commands of the `excellgen` tool. Each returns the process exit code:
// 0 on success, 1 on any error (after printing it to stderr).
#pragma once

#include <string>

namespace exg::cli {

int cmd_info(int argc, char** argv);
int cmd_render(int argc, char** argv);
int cmd_convert(int argc, char** argv);
int cmd_bake(int argc, char** argv);
int cmd_eval(int argc, char** argv);
int cmd_select(int argc, char** argv);
int cmd_generate(int argc, char** argv);
int cmd_tiles(int argc, char** argv);

// Prints "excellgen <command>: <message>" to stderr and returns 1.
int fail(const char* command, const std::string& message);

}  // namespace exg::cli
