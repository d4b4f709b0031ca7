// Orientation: how a probe file's directions map into ours.
//
// A file read with our layout formulas gives, for each texel, a "file
// direction" d. Its radiance arrives from our-world direction
//     w = worldFromFile * d
// where worldFromFile = R * S * C: C is the convention preset (the file's
// tool's layout and world axes mapped into ours), then S the mirror, then R
// the rotation, both applied to the environment. Cube presets whose faces
// are stored in another order also carry a face permutation, applied to
// cube-layout images when they are read (see applyCubeFaceOrder).
#pragma once
#include <array>
#include <string>
#include <string_view>
#include <vector>

#include <glm/mat3x3.hpp>

#include "ibl/error.h"
#include "ibl/image.h"
#include "ibl/layout.h"

namespace ibl {

using dmat3 = glm::dmat3;

// How the face image stored in a file slot is turned to become our face
// image (docs/conventions.md). With face-plane coordinates (a right, b down,
// each in [-1, 1], CONVENTIONS.md "cube"), the slot's point (a, b) lands at
// our face's point:
//   identity (a, b)     rotate90cw (-b, a)    rotate180 (-a, -b)
//   rotate90ccw (b, -a) flipH (-a, b)         flipV (a, -b)
//   transpose (b, a)    antitranspose (-b, -a)
// ("cw": the image as displayed, top row first, turns clockwise.)
enum class FaceOrient : unsigned char {
    identity, rotate90cw, rotate180, rotate90ccw, flipH, flipV, transpose, antitranspose
};
dvec2 orientFacePoint(FaceOrient o, dvec2 slotAb);

// Rotation of the environment by yaw (about +Y), then pitch (about +X), then
// roll (about +Z), degrees, right-handed: R = Ry(yaw) * Rx(pitch) * Rz(roll).
// A positive yaw of 90 moves the content at +Z (latlong centre) to +X
// (latlong u = 0.25): the latlong image shifts left by yaw / 360 of its width.
dmat3 rotationYawPitchRollDeg(double yawDeg, double pitchDeg, double rollDeg);
// Mirror of the environment across the plane normal to an axis ('x', 'y', 'z').
Result<dmat3> mirrorMatrix(std::string_view axis);
Result<dmat3> parseRotation(std::string_view yawPitchRoll);  // "yaw,pitch,roll"

// The rotation of smallest angle taking direction `from` to `to` (finite,
// non-zero, any length): about cross(from, to) by the angle between them;
// the identity when they agree; when they are opposite, a half turn about
// the axis perpendicular to `from` nearest to the coordinate axis `from` is
// least aligned with.
dmat3 rotationBetween(const dvec3& from, const dvec3& to);
// A direction: "x,y,z" (finite, not all zero; normalised) or
// "azimuth,elevation" in degrees as `ibl info` prints them (azimuth 0 at +Z,
// 90 at +X; elevation 90 at +Y): (sin az cos el, sin el, cos az cos el).
Result<dvec3> parseDirection(std::string_view text);

struct Convention {
    std::string name;
    std::string description;  // one line: the tool, its axes and the mapping
    dmat3 worldFromFile{1.0};
    // For cube layouts: slot k of a file in this convention holds our face
    // faceInSlot[k] (identity for most presets).
    std::array<int, 6> faceInSlot{0, 1, 2, 3, 4, 5};
    // ... turned by faceOrientInSlot[k] (identity for most presets).
    std::array<FaceOrient, 6> faceOrientInSlot{};
    bool cubeOnly = false;  // meaningful only for cube-layout files
};
const std::vector<Convention>& conventions();
Result<Convention> findConvention(std::string_view name);

// Which way applyCubeFaceOrder moves faces: fileToOurs when reading a file
// of the convention (slot k becomes our face faceInSlot[k], turned by
// faceOrientInSlot[k]), oursToFile when writing one (the exact inverse).
enum class FaceOrder : unsigned char { fileToOurs, oursToFile };

// Reorders the faces of a cube-layout image held in a file of convention c
// into our face order (in place; a no-op for the identity order), or with
// oursToFile our faces into the convention's slots.
// Slot k is the region cubeGrid(layout) gives face index k, read in table
// orientation (un-turning the cross cells marked rotated180). Faces are
// moved and turned texel for texel (exact). Non-cube layouts, sizes that do
// not fit the layout and a faceInSlot that is not a permutation are left
// unchanged (the last is asserted in debug builds).
void applyCubeFaceOrder(Image& cubeImage, Layout layout, const Convention& c,
                        FaceOrder order = FaceOrder::fileToOurs);

// The inverse of c.worldFromFile (a signed permutation: its transpose). A
// file written for convention c holds, at file direction d, our radiance
// from c.worldFromFile * d; converting our probe with worldFromFile =
// fileFromWorld(c) and then applyCubeFaceOrder(..., oursToFile) makes it.
dmat3 fileFromWorld(const Convention& c);
// Whether a file of convention c is laid out exactly as ours (identity
// matrix and face order: openexr, mitsuba).
bool isIdentityConvention(const Convention& c);

}  // namespace ibl
