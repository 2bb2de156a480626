// tinygltf's implementation, compiled once per program that reads levels (the
// offline library has its own copy, so programs linking it leave this out).
#define TINYGLTF_IMPLEMENTATION
#include <tiny_gltf.h>
