// A tile's generator state (TileResult) as a generation-cache entry, so that a
// tile read from the cache can also serve the tiles that continue it: without
// it, a new tile next to cached ones regenerates the whole cone below it.
//
// Entry (little-endian): "EXGT", format 1, the key, payload size, CRC-32 of the
// payload, CRC-32 of this header; then the tile, its core, the claimed bands and
// the GCA trajectory, each array with its length. A damaged, truncated or
// foreign entry is refused by name (the tile is then generated when needed).
#pragma once

#include <cstdint>
#include <vector>

#include "core/status.h"
#include "generate/generation_cache.h"
#include "generate/tiles/tiled_generator.h"

namespace exg::tiles {

// The state entry's key, derived from the tile's splat entry key.
CacheKey tile_state_key(const CacheKey& tile_key);

std::vector<uint8_t> encode_tile_state(const CacheKey& key, const TileResult& state);
// `expected` is the tile the entry must hold.
Status decode_tile_state(const CacheKey& key, const CellCoord& expected, const uint8_t* bytes, size_t size, TileResult& out);

}  // namespace exg::tiles
