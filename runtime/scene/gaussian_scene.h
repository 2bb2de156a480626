// A set of 3D Gaussians as structure of arrays, stored the way trainers store them
// (log scales, logit opacity, SH coefficients, unnormalised w-first quaternions) so
// a PLY round trip is bit-exact. Everything in the project reads and writes this type.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace exg {

constexpr float kShC0 = 0.28209479177387814f;  // Y_0^0, displayed colour = 0.5 + kShC0 * f_dc

// Number of SH coefficients per colour channel for a degree (1, 4, 9, 16).
constexpr int sh_coeff_count(int degree) { return (degree + 1) * (degree + 1); }

// Axis convention of the file a scene came from. Scenes in memory always use the
// file's own axes except where a reader converts (SPZ: RUB -> RDF).
enum class AxisConvention {
  unknown,
  rdf,  // COLMAP / original 3DGS trainer: x right, y down, z forward; up = -y
  rub,  // SPZ, OpenGL-style: x right, y up, z back
};

const char* axis_convention_name(AxisConvention a);

struct GaussianScene {
  int sh_degree = 0;                  // 0..3
  std::vector<float> positions;       // 3 per Gaussian: x y z
  std::vector<float> log_scales;      // 3 per Gaussian: natural log of the axis scales
  std::vector<float> rotations;       // 4 per Gaussian: w x y z, not necessarily unit length
  std::vector<float> opacity_logits;  // 1 per Gaussian: logit of the opacity
  // SH coefficients, coefficient-major with RGB innermost: sh[(i*K + k)*3 + c],
  // K = sh_coeff_count(sh_degree); k = 0 is the DC term (f_dc).
  std::vector<float> sh;
  // Optional per-Gaussian feature channels (e.g. distilled semantic features),
  // feature_names.size() floats per Gaussian.
  std::vector<std::string> feature_names;
  std::vector<float> features;

  // Axis convention the data came with (after any conversion a reader made, the
  // scene's axes are always described by `axes`).
  AxisConvention source_axes = AxisConvention::unknown;
  AxisConvention axes = AxisConvention::unknown;

  size_t size() const { return opacity_logits.size(); }
  int sh_coeffs() const { return sh_coeff_count(sh_degree); }
  size_t feature_count() const { return feature_names.size(); }

  // Resizes every array for n Gaussians at the current SH degree and feature count.
  void resize(size_t n);
  void clear();
  // Appends `other`'s Gaussians (same SH degree and feature channels; an empty scene takes other's as they are).
  void append(const GaussianScene& other);
  // Checks that every array has the size n Gaussians need; returns "" or the reason.
  std::string check_consistent() const;
};

inline float sigmoid(float x) { return 1.0f / (1.0f + __builtin_expf(-x)); }

}  // namespace exg
