// First-hit visibility of a Scene through every pixel centre, by scan conversion: the depth a
// ray cast gives (along the optical axis, from the triangle's plane) and the triangle hit.
#pragma once

#include <cstdint>

#include "orchard_render/camera.h"
#include "orchard_render/scene.h"

namespace orchard_render {

// z (H*W) optical depth, +inf where nothing is hit; tri (H*W) index into the Scene's draw
// order, -1 where nothing is hit. Returns the number of triangles drawn.
int renderVisibility(const Scene& scene, const Camera& cam, float* z, int32_t* tri);

}  // namespace orchard_render
