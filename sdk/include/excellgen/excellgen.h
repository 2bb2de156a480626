/* excellgen runtime C API: load a baked exemplar bundle, build conditioning for
 * a volume, generate splats. The runtime's only public header; C99.
 *
 * Conventions
 *  - Every call returns exg_result; exg_result_string() names it. No exception
 *    crosses this API. Failures are also reported to the host's logger with a
 *    stable message id (exg_message_id) and a text naming what is wrong.
 *  - Description structs start with struct_size (set it to sizeof) and are
 *    zero-initialised by the host: 0 means "default" for every field. Fields
 *    are only ever appended: the library accepts every struct_size from a
 *    struct's first release to its own, so a host built against an older
 *    header keeps working (fields it lacks read as zero; output structs are
 *    written up to the host's size only). Other sizes: EXG_ERROR_STRUCT_SIZE.
 *  - No hidden threads: parallel work goes through the host's parallel_for hook
 *    (serial when absent). Results are bit-identical for any thread count.
 *  - Threads: a context may be used from several threads at once; then its
 *    allocator, logger and parallel_for hooks must be safe to call from any of
 *    them (parallel_for may be entered by several callers at once). Bundles,
 *    conditionings and splats are immutable once made: any number of threads
 *    may read them and generate from them at once. Destroying an object must
 *    not overlap any use of it; objects made through a context are destroyed
 *    before it. The library keeps no global mutable state (its CPU kernel
 *    choice is made once from a CPU check, with no loader-time resolvers, so
 *    it works in hosts built with ThreadSanitizer or MemorySanitizer).
 *  - Coordinates of conditioning are in the bundle's canonical space: the
 *    exemplar's region cube mapped to [-1, 1)^3, +y up. The placement maps
 *    canonical space to the host's world.
 */
#ifndef EXCELLGEN_H
#define EXCELLGEN_H

#include <stddef.h>
#include <stdint.h>

#include "excellgen_version.h"

/* What the library exports: the shared library is built with hidden
 * visibility, so these calls are its whole ABI (nm -D lists nothing else). */
#if defined(_WIN32)
#if defined(EXG_BUILDING_LIBRARY)
#define EXG_API __declspec(dllexport)
#else
#define EXG_API
#endif
#elif defined(__GNUC__) || defined(__clang__)
#define EXG_API __attribute__((visibility("default")))
#else
#define EXG_API
#endif

#ifdef __cplusplus
extern "C" {
#endif

#define EXG_API_VERSION_MAJOR 0
#define EXG_API_VERSION_MINOR 7
#define EXG_API_VERSION ((EXG_API_VERSION_MAJOR << 16) | EXG_API_VERSION_MINOR)

typedef enum exg_result {
  EXG_OK = 0,
  EXG_ERROR_NULL_POINTER = 1,        /* a required pointer argument is NULL */
  EXG_ERROR_STRUCT_SIZE = 2,         /* struct_size is no size this library accepts (see Conventions) */
  EXG_ERROR_VERSION_MISMATCH = 3,    /* header/library API or bundle format version differ */
  EXG_ERROR_INVALID_ARGUMENT = 4,    /* a parameter is out of range */
  EXG_ERROR_IO = 5,                  /* a file could not be read */
  EXG_ERROR_MALFORMED = 6,           /* the bytes are not a valid bundle */
  EXG_ERROR_CORRUPT = 7,             /* checksum mismatch */
  EXG_ERROR_UNTRAINED_BUNDLE = 8,    /* the bundle holds no network weights */
  EXG_ERROR_EMPTY_CONDITIONING = 9,  /* the volume covers no coarse cell */
  EXG_ERROR_OUTSIDE_GRID = 10,       /* the volume lies outside the bundle's grid */
  EXG_ERROR_OVER_BUDGET = 11,        /* the result would exceed the memory budget */
  EXG_ERROR_OUT_OF_MEMORY = 12,      /* the host allocator returned NULL */
  EXG_ERROR_INTERNAL = 13,
  EXG_ERROR_NO_DEVICE = 14           /* no suitable Vulkan device, queue or format */
} exg_result;

/* A static English name of a result ("ok", "struct_size is no size ..."); never NULL. Thread-safe. */
EXG_API const char* exg_result_string(exg_result result);

/* Stable ids of the messages the library logs (tests and hosts may match them). */
typedef enum exg_message_id {
  EXG_MSG_NULL_POINTER = 1001,
  EXG_MSG_STRUCT_SIZE = 1002,
  EXG_MSG_API_VERSION = 1003,
  EXG_MSG_INVALID_ARGUMENT = 1004,
  EXG_MSG_BUNDLE_LOADED = 1100,
  EXG_MSG_BUNDLE_REJECTED = 1101,
  EXG_MSG_BUNDLE_UNTRAINED = 1102,
  EXG_MSG_CONDITIONING_EMPTY = 1201,
  EXG_MSG_CONDITIONING_OUTSIDE_GRID = 1202,
  EXG_MSG_CONDITIONING_INVALID = 1203,
  EXG_MSG_GENERATED = 1300,
  EXG_MSG_OVER_BUDGET = 1301,
  EXG_MSG_GENERATION_FAILED = 1302,
  EXG_MSG_CACHE_HIT = 1303,      /* info: a result read from the generation cache */
  EXG_MSG_CACHE_PROBLEM = 1304,  /* warning: a damaged cache entry was regenerated, or an entry could not be stored */
  EXG_MSG_ALLOCATION_FAILED = 1401,
  EXG_MSG_RENDERER_FAILED = 1501
} exg_message_id;

/* The enumerator's name of a message id ("EXG_MSG_CACHE_HIT"), static; "EXG_MSG_UNKNOWN" for
 * an id this library does not know. For logs a host keeps: the ids and names never change. */
EXG_API const char* exg_message_name(uint32_t message_id);

typedef enum exg_log_level { EXG_LOG_DEBUG = 0, EXG_LOG_INFO = 1, EXG_LOG_WARNING = 2, EXG_LOG_ERROR = 3 } exg_log_level;

/* The host's allocator receives the library's handles (context, bundle,
 * conditioning, splats, renderer) and every result block (the splats of
 * exg_generate). Working memory comes from the C++ global heap (operator new)
 * instead: generation scratch (GCA state, patch tables, search buffers), a
 * bundle's prepared search structures and network weights, the bytes of a
 * file-loaded or EXG_BUNDLE_LOAD_COPY bundle, generation cache entries being
 * read or written, and the renderer's CPU-side sort buffers.
 * memory_budget_bytes bounds a generation's result; its scratch grows with the
 * conditioning (bounded by the GCA's voxel limit). */
typedef struct exg_allocator {
  /* Both NULL: malloc/free. alignment is a power of two <= 64. */
  void* (*allocate)(void* user, size_t size, size_t alignment);
  void (*release)(void* user, void* pointer);
  void* user;
} exg_allocator;

typedef struct exg_logger {
  void (*log)(void* user, exg_log_level level, uint32_t message_id, const char* message);
  void* user;
} exg_logger;

/* Runs task(task_data, i) for every i in [0, count) and returns when all are done. */
typedef void (*exg_task_fn)(void* task_data, uint32_t index);  /* may be called from any of the hook's threads */
typedef struct exg_parallel {
  void (*parallel_for)(void* user, uint32_t count, exg_task_fn task, void* task_data);
  void* user;
  uint32_t workers; /* threads the hook may use (a hint for splitting work); 0: 1 */
} exg_parallel;

typedef struct exg_context_desc {
  uint32_t struct_size; /* sizeof(exg_context_desc) */
  uint32_t api_version; /* EXG_API_VERSION of the header the host compiled against */
  exg_allocator allocator;
  exg_logger logger;
  exg_parallel parallel;
} exg_context_desc;

typedef struct exg_context exg_context;
typedef struct exg_bundle exg_bundle;
typedef struct exg_conditioning exg_conditioning;
typedef struct exg_splats exg_splats;

/* The library's EXG_API_VERSION (a host may compare it with the header's). Thread-safe. */
EXG_API uint32_t exg_library_api_version(void);
/* The library's release version, EXG_VERSION_STRING of the build ("0.1.0"). */
EXG_API const char* exg_library_version(void);

/* Makes a context: the host's allocator, logger and parallel_for hook for every
 * object made through it. desc is copied. Errors: EXG_ERROR_NULL_POINTER,
 * EXG_ERROR_STRUCT_SIZE, EXG_ERROR_VERSION_MISMATCH (another API major, or a
 * newer minor than this library's), EXG_ERROR_INVALID_ARGUMENT (one allocator
 * callback without the other), EXG_ERROR_OUT_OF_MEMORY; each is also logged
 * through desc's logger. *out is NULL on failure. */
EXG_API exg_result exg_context_create(const exg_context_desc* desc, exg_context** out);
/* Frees the context (NULL: nothing). Every object made through it must be destroyed first. */
EXG_API void exg_context_destroy(exg_context* ctx);

/* --- bundles ------------------------------------------------------------- */
#define EXG_BUNDLE_LOAD_COPY 0x1u /* copy the bytes (otherwise they must outlive the bundle, 8-byte aligned) */

/* Loads and verifies a baked bundle (header, section table, FlatBuffers
 * verification, semantic checks, section checksums) and prepares it for
 * generation (network weights, the exemplar's patch index: the costly part,
 * done once per bundle). Zero-copy unless EXG_BUNDLE_LOAD_COPY: then `bytes`
 * may be freed on return. Errors: EXG_ERROR_NULL_POINTER, EXG_ERROR_INVALID_ARGUMENT
 * (unknown flags), EXG_ERROR_MALFORMED, EXG_ERROR_CORRUPT, EXG_ERROR_VERSION_MISMATCH
 * (another bundle format major, or a newer minor that needs a newer runtime),
 * EXG_ERROR_OUT_OF_MEMORY; the log names what is wrong. An untrained bundle loads
 * (its info says trained = 0) and exg_generate refuses it. The bundle is
 * immutable once loaded: any number of threads may use it at once. */
EXG_API exg_result exg_bundle_load_memory(exg_context* ctx, const void* bytes, size_t size, uint32_t flags, exg_bundle** out);
/* The same from a file the library reads whole into memory it owns. Also EXG_ERROR_IO (naming the path). */
EXG_API exg_result exg_bundle_load_file(exg_context* ctx, const char* path, exg_bundle** out);
/* Frees a bundle (NULL: nothing); no generation from it may be running, and
 * conditionings built for it stay valid (they hold cells only). */
EXG_API void exg_bundle_destroy(exg_bundle* bundle);

typedef struct exg_bundle_info {
  uint32_t struct_size;
  uint32_t format_version;
  uint32_t fine_resolution, coarse_resolution;
  uint32_t fine_voxels, coarse_voxels;
  uint32_t bank_gaussians;
  uint32_t sh_degree;
  uint32_t trained; /* 1 when the bundle holds network weights */
  const char* credit;  /* attribution to ship with the content; valid while the bundle lives */
  const char* licence;
  /* API 0.6: the capture's physical size, metres per coarse cell of the
   * canonical cube (bake --height-m / --metres-per-unit); 0 when not recorded. */
  double coarse_cell_metres;
} exg_bundle_info;
/* Fills *info (set info->struct_size first); the strings live as long as the bundle. */
EXG_API exg_result exg_bundle_get_info(const exg_bundle* bundle, exg_bundle_info* info);

/* --- conditioning (coarse voxels of the bundle's grid) -------------------- */
/* Every builder makes an immutable set of the bundle's coarse cells (owned by
 * the caller: exg_conditioning_destroy) or fails with EXG_ERROR_NULL_POINTER,
 * EXG_ERROR_INVALID_ARGUMENT (non-finite or degenerate input, naming it),
 * EXG_ERROR_EMPTY_CONDITIONING (the volume covers no cell) or
 * EXG_ERROR_OUTSIDE_GRID (it misses the canonical cube). Thread-safe.
 * count cells, 3 coordinates each in [0, coarse_resolution). */
EXG_API exg_result exg_conditioning_from_cells(exg_context* ctx, const exg_bundle* bundle, const uint32_t* cells_xyz,
                                       size_t count, exg_conditioning** out);
/* Box centre + rotation * [-h, h]^3 in canonical units; rotation_row_major NULL: identity. */
EXG_API exg_result exg_conditioning_from_box(exg_context* ctx, const exg_bundle* bundle, const float center[3],
                                     const float half_extents[3], const float* rotation_row_major,
                                     exg_conditioning** out);
typedef enum exg_mesh_fill { EXG_MESH_SURFACE = 0, EXG_MESH_SOLID = 1 } exg_mesh_fill;
/* Triangles (3 indices each) over positions (3 floats each) in canonical units. */
EXG_API exg_result exg_conditioning_from_mesh(exg_context* ctx, const exg_bundle* bundle, const float* positions,
                                      size_t vertex_count, const uint32_t* indices, size_t index_count,
                                      exg_mesh_fill fill, exg_conditioning** out);
/* The cells holding at least one of count points (3 floats each, canonical units): the bake's rule
 * for an exemplar's own coarse cells, so passing another capture's Gaussian centres (those above the
 * bundle's opacity threshold, mapped into the canonical cube) generates this bundle's appearance in
 * that capture's shape. Points outside [-1, 1)^3 are skipped; EXG_ERROR_OUTSIDE_GRID when all are. */
EXG_API exg_result exg_conditioning_from_points(exg_context* ctx, const exg_bundle* bundle, const float* positions,
                                        size_t count, exg_conditioning** out);
/* samples_x * samples_z heights (canonical y) over the x-z square [-1, 1]^2, z outer. */
EXG_API exg_result exg_conditioning_from_height_field(exg_context* ctx, const exg_bundle* bundle, const float* heights,
                                              uint32_t samples_x, uint32_t samples_z, uint32_t thickness,
                                              exg_conditioning** out);
/* The cells a conditioning holds (3 coordinates each); valid while it lives. */
EXG_API exg_result exg_conditioning_cells(const exg_conditioning* cond, const uint32_t** cells_xyz, size_t* count);
/* Frees a conditioning (NULL: nothing); no exg_generate using it may be running. */
EXG_API void exg_conditioning_destroy(exg_conditioning* cond);

/* --- generation ------------------------------------------------------------ */
typedef struct exg_placement {
  float rotation[9];    /* row-major proper rotation; all zero: identity */
  float translation[3];
  float scale;          /* uniform; 0: 1 */
} exg_placement;

typedef enum exg_search_mode { EXG_SEARCH_EXACT = 0, EXG_SEARCH_FAST = 1 } exg_search_mode;

typedef struct exg_generate_desc {
  uint32_t struct_size; /* sizeof(exg_generate_desc) */
  const exg_conditioning* conditioning;
  uint64_t seed;                /* 0: 1, the CLI's default (so seeds 0 and 1 give the same result) */
  exg_placement placement;
  uint32_t gca_steps;           /* stochastic steps; 0: 7 */
  uint32_t gca_mode_steps;      /* mode-seeking steps; 0: 1 */
  uint32_t patch_iterations;    /* 0: 7 */
  uint32_t patch_vote_iterations; /* 0: 5 (must not exceed patch_iterations) */
  float patch_feature_weight;   /* w of the patch distance; 0: 0.5 */
  exg_search_mode search;       /* 0: exact */
  size_t memory_budget_bytes;   /* 0: no limit; else EXG_ERROR_OVER_BUDGET (the log names the bytes needed) for a
                                   result larger than this, refused before its splats are allocated */
  uint32_t flags;               /* EXG_GENERATE_* bits; 0: defaults */
} exg_generate_desc;

/* Voting keeps only strict majorities, as in the paper, and may empty coarse
 * cells of the conditioning; by default such a cell keeps its best-supported voxel. */
#define EXG_GENERATE_STRICT_VOTE 0x1u
/* Each generated voxel copies its plain nearest exemplar patch, as in the paper;
 * by default sources are balanced so a few exemplar patches do not supply most
 * of the result (see README, "Source balancing"). */
#define EXG_GENERATE_PLAIN_SOURCES 0x2u
/* The patch distance compares the fine 5^3 patches only, as in the paper; by
 * default it also compares their coarse context (which conditioning cells around
 * each are occupied), so the result draws on the exemplar's parts where the
 * coarse shape says (see README, "Coarse context"). */
#define EXG_GENERATE_NO_COARSE_CONTEXT 0x4u

typedef struct exg_generate_stats {
  uint32_t struct_size;
  double gca_ms, patch_ms, assemble_ms, total_ms;
  uint32_t conditioning_cells, gca_voxels, voxels;
  size_t splats;
  uint32_t from_cache; /* 1: the splats came from the generation cache (API 0.3; older hosts pass the smaller size) */
} exg_generate_stats;

/* Generates splats for one volume: GCA on the conditioning, patch consistency
 * against the bundle's exemplar, Gaussian assembly from its bank, then the
 * placement. The result is one block from the host's allocator, owned by the
 * caller (exg_splats_destroy). Deterministic: the same bundle, conditioning,
 * desc and library version give the same bytes with any thread count.
 * Thread-safe: several threads may generate from one bundle and context at
 * once. Errors: EXG_ERROR_NULL_POINTER, EXG_ERROR_STRUCT_SIZE,
 * EXG_ERROR_UNTRAINED_BUNDLE, EXG_ERROR_EMPTY_CONDITIONING,
 * EXG_ERROR_INVALID_ARGUMENT (a conditioning of another bundle's grid, a field
 * out of range, unknown flags or search mode, a placement that is not a proper
 * rotation with a positive finite scale), EXG_ERROR_OVER_BUDGET,
 * EXG_ERROR_OUT_OF_MEMORY, EXG_ERROR_INTERNAL; each logged with its reason.
 * *out is NULL on failure. */
EXG_API exg_result exg_generate(exg_context* ctx, const exg_bundle* bundle, const exg_generate_desc* desc, exg_splats** out);

/* --- generation cache (level loads) ---------------------------------------- */
/* With a cache set, exg_generate first looks for a stored result of the same
 * bundle content, conditioning, seed and parameters (and library version) and
 * returns it, placed, with the bytes a fresh generation gives; otherwise it
 * generates and stores the result. The placement is not part of the key: one
 * entry serves every placement. A damaged or truncated entry is detected by its
 * checksums, logged (EXG_MSG_CACHE_PROBLEM) and regenerated; hits are logged as
 * EXG_MSG_CACHE_HIT. Entries are a few tens of bytes a splat. */
typedef struct exg_cache_desc {
  uint32_t struct_size; /* sizeof(exg_cache_desc) */
  /* Entries as files NAME.exgc in this existing folder, written atomically.
   * NULL: the host's storage through the two calls below. */
  const char* folder;
  /* read: copies up to capacity bytes of entry `name` into buffer and returns
   * the entry's full size (0: no such entry); called with capacity 0 to learn
   * the size first. write: stores the bytes under name, returns 1 on success.
   * Both may be called from several threads at once. */
  size_t (*read)(void* user, const char* name, void* buffer, size_t capacity);
  int (*write)(void* user, const char* name, const void* bytes, size_t size);
  void* user;
} exg_cache_desc;

/* Sets the context's cache (desc NULL: none). The folder string is copied. Must
 * not overlap an exg_generate on the same context. */
EXG_API exg_result exg_context_set_cache(exg_context* ctx, const exg_cache_desc* desc);

/* Splats in the host's world (placement applied), structure of arrays, the
 * 3DGS trainer's conventions: log scales, logit opacity, w-first quaternions,
 * SH coefficient-major with RGB innermost ((sh_degree+1)^2 * 3 floats a splat). */
typedef struct exg_splats_data {
  size_t count;
  uint32_t sh_degree;
  const float* positions;      /* 3 a splat */
  const float* log_scales;     /* 3 a splat */
  const float* rotations;      /* 4 a splat */
  const float* opacity_logits; /* 1 a splat */
  const float* sh;             /* 3 (sh_degree+1)^2 a splat */
} exg_splats_data;
/* Pointers into the result block, valid until exg_splats_destroy. */
EXG_API exg_result exg_splats_view(const exg_splats* splats, exg_splats_data* out);
/* The generation's timings and counts (set out->struct_size first). */
EXG_API exg_result exg_splats_stats(const exg_splats* splats, exg_generate_stats* out);
/* Returns the block to the host's allocator (NULL: nothing); the context must still live. */
EXG_API void exg_splats_destroy(exg_splats* splats);

/* --- exemplar-scale volumes in tiles (API 0.5) ------------------------------ */
/* A volume whose fine voxel keeps the capture's physical size, of any extent:
 * coarse cells on an unbounded lattice in the volume's frame (metres, y up;
 * cell (x, y, z) spans [x, x + 1) * cell_size), generated in tiles of the
 * bundle's coarse resolution in cells that continue each other without seams
 * (README "Exemplar-scale volumes"). Tiles come in 8 colours by the parity of
 * their coordinates: colour = {0, 1, 3, 2, 5, 6, 4, 7}[(x & 1) + 2 (y & 1) + 4 (z & 1)]
 * (a Gray code); a tile continues its lower-colour neighbours (the 26 around
 * it), so generating one generates that cone below it first (at most 7 steps
 * deep, reaching 1 tile in z and 3 in x and y) and keeps it until released.
 * A tile's splats are the same bytes
 * whatever order tiles are asked for, whichever were released before, and with
 * any thread count. One tiled volume is used by one thread at a time. */
typedef struct exg_tiled_volume exg_tiled_volume;

typedef enum exg_tiled_shape {
  EXG_TILED_CELLS = 0,        /* cells_xyz: the lattice cells themselves */
  EXG_TILED_BOX = 1,          /* the cells whose centres lie in [box_min, box_max] */
  EXG_TILED_SURFACE_BAND = 2, /* over a ground mesh's top surface in the plan rectangle, band_height metres deep */
  EXG_TILED_MESH = 3          /* API 0.6: the cells a mesh (positions, indices) overlaps, and with mesh_fill
                                 EXG_MESH_SOLID those it encloses; at most 1023 cells along an axis */
} exg_tiled_shape;

typedef struct exg_tiled_desc {
  uint32_t struct_size; /* sizeof(exg_tiled_desc) */
  exg_tiled_shape shape;
  const int32_t* cells_xyz; /* EXG_TILED_CELLS: 3 per cell */
  size_t cell_count;
  float box_min[3], box_max[3]; /* EXG_TILED_BOX, metres */
  const float* positions;   /* EXG_TILED_SURFACE_BAND: the ground mesh; EXG_TILED_MESH: the volume; 3 floats a vertex, metres */
  size_t vertex_count;
  const uint32_t* indices;  /* 3 a triangle */
  size_t index_count;
  float plan_min[2], plan_max[2]; /* (x, z) rectangle the band covers */
  float band_height;        /* metres above the surface */
  float cell_size;          /* metres per coarse cell; 0: the bundle's recorded physical scale */
  uint32_t margin;          /* cells of context around each tile; 0: a quarter of a tile */
  uint64_t seed;            /* 0: 1 */
  exg_search_mode search;   /* 0: exact */
  uint32_t flags;           /* EXG_GENERATE_* bits, as exg_generate */
  exg_mesh_fill mesh_fill;  /* API 0.6, EXG_TILED_MESH: EXG_MESH_SURFACE (0) or EXG_MESH_SOLID */
} exg_tiled_desc;

/* Builds the volume's lattice and tile list (no generation yet). Errors:
 * EXG_ERROR_NULL_POINTER, EXG_ERROR_STRUCT_SIZE, EXG_ERROR_UNTRAINED_BUNDLE,
 * EXG_ERROR_INVALID_ARGUMENT (an unknown shape or flag, a bundle without a
 * physical scale and cell_size 0, an empty or too large volume, bad geometry),
 * EXG_ERROR_OUT_OF_MEMORY; each logged with its reason. The bundle must outlive it. */
EXG_API exg_result exg_tiled_volume_create(exg_context* ctx, const exg_bundle* bundle, const exg_tiled_desc* desc,
                                           exg_tiled_volume** out);
EXG_API void exg_tiled_volume_destroy(exg_tiled_volume* volume);
/* The tiles that hold cells, sorted by z, then y, then x; tile (x, y, z) covers
 * lattice cells [x T, (x + 1) T) per axis, T = *tile_cells. */
EXG_API exg_result exg_tiled_volume_tiles(const exg_tiled_volume* volume, const int32_t** tiles_xyz, size_t* count,
                                          uint32_t* tile_cells);
/* Generates a tile (and the earlier tiles it continues, when not held) and
 * returns the splats it owns, in the volume's frame; together the tiles' splats
 * are the field, each splat in one tile. EXG_ERROR_INVALID_ARGUMENT for a tile
 * without cells. */
EXG_API exg_result exg_tiled_volume_generate_tile(exg_tiled_volume* volume, const int32_t tile_xyz[3], exg_splats** out);
/* Drops a tile's result (a later request regenerates it identically); a tile
 * not held is nothing to do. */
EXG_API exg_result exg_tiled_volume_release_tile(exg_tiled_volume* volume, const int32_t tile_xyz[3]);
/* API 0.7: the designer's brush on an exemplar-scale volume. EXG_CELLS_ADD adds
 * the `count` lattice cells of cells_xyz (3 ints a cell), EXG_CELLS_REMOVE
 * removes them. Every tile whose splats this changes is released (the tiles
 * whose windows hold a changed cell, the neighbours of a tile that appears or
 * disappears, and the tiles that continue those) and listed in *changed_tiles
 * (3 ints a tile, sorted like exg_tiled_volume_tiles; tiles left without cells
 * included; valid until the next edit or destroy): a host regenerates the ones
 * it shows. Every other held tile stays: the volume is then the one
 * exg_tiled_volume_create makes from the edited cells, tile for tile the same
 * bytes. exg_tiled_volume_tiles' list is updated. Errors (nothing changed):
 * EXG_ERROR_NULL_POINTER, EXG_ERROR_INVALID_ARGUMENT (an unknown edit, a cell
 * beyond +-2^22, more cells than the volume's limit, an edit that would leave
 * no cell). */
typedef enum exg_cell_edit { EXG_CELLS_ADD = 0, EXG_CELLS_REMOVE = 1 } exg_cell_edit;
EXG_API exg_result exg_tiled_volume_edit_cells(exg_tiled_volume* volume, exg_cell_edit edit, const int32_t* cells_xyz,
                                               size_t count, const int32_t** changed_tiles, size_t* changed_count);
/* API 0.7: the volume's lattice cells (3 ints a cell, sorted by z, then y, then
 * x; valid until the next edit or destroy): what a level saves after edits. */
EXG_API exg_result exg_tiled_volume_cells(const exg_tiled_volume* volume, const int32_t** cells_xyz, size_t* count);
/* API 0.7: releases every held tile that generating the `count` tiles of
 * tiles_xyz (3 ints a tile) does not need: the tiles themselves and the cones
 * below them stay; a streaming host passes what it plans and shows. Tiles not
 * in the volume are nothing to keep. *released (may be NULL): how many went. */
EXG_API exg_result exg_tiled_volume_release_except(exg_tiled_volume* volume, const int32_t* tiles_xyz, size_t count,
                                                   size_t* released);

#ifdef __cplusplus
}
#endif

#endif /* EXCELLGEN_H */
