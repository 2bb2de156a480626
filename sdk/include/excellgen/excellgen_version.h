/* excellgen's release version: the one place it is written. CMake reads it
 * (project version, package version file, SONAME), the baker writes it into
 * every bundle's metadata ("excellgen X.Y.Z"), exg_library_version() returns it.
 * A release bumps PATCH for fixes, MINOR for additions that keep the C API and
 * bundles compatible, MAJOR otherwise (README, "Use it in your engine"). */
#ifndef EXCELLGEN_VERSION_H
#define EXCELLGEN_VERSION_H

#define EXG_VERSION_MAJOR 0
#define EXG_VERSION_MINOR 1
#define EXG_VERSION_PATCH 0
#define EXG_VERSION_STRING "0.1.0"

#endif /* EXCELLGEN_VERSION_H */
