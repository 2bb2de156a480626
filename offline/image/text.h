// A tiny built-in bitmap font (5x7 glyphs: digits and a few signs) for labelling
// pictures people choose from, e.g. the selection sheet's cluster ids and sizes,
// without a font dependency. Unknown characters draw as blanks.
#pragma once

#include <cstdint>
#include <string>

namespace exg {

inline constexpr int kGlyphWidth = 5;
inline constexpr int kGlyphHeight = 7;

// Pixels a label takes at `scale` (1 pixel of padding around, 1 between glyphs).
int text_width(const std::string& text, int scale);
int text_height(int scale);

// Draws `text` on a dark box with its top-left at (x, y) into an RGB8 image of
// width x height, clipped to the image.
void draw_label(uint8_t* rgb, int width, int height, int x, int y, const std::string& text, int scale);

}  // namespace exg
