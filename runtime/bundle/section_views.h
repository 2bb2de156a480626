// FlatBuffers tables -> the plain views of bundle_views.h (inside bundle/ only).
#pragma once

#include <vector>

#include "bundle/bundle_views.h"
#include "bundle_generated.h"

namespace exg::bundle_decode {

BundleMetadataView view_of(const schema::Metadata& m);
std::vector<VoxelLevelView> view_of(const schema::ExemplarVoxels& v);
GaussianBankView view_of(const schema::GaussianBank& b);
NetworkWeightsView view_of(const schema::NetworkWeights& w);

}  // namespace exg::bundle_decode
