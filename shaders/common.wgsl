// Shared by every rockdem pipeline: the view uniform, world → clip, and colour decoding.
// Prepended to each pipeline's own file when the renderer builds its shader modules.

struct View {
    // World point at the centre of the viewport, m.
    centre: vec2<f32>,
    // Scale, pixels per metre.
    px_per_m: f32,
    // 1 when the target format encodes sRGB (colours are turned linear here), 0 otherwise.
    srgb_target: u32,
    // Viewport size, pixels.
    viewport: vec2<f32>,
    // Disk outline width, pixels (0: none).
    outline_px: f32,
    _pad: f32,
};

@group(0) @binding(0) var<uniform> view: View;

// The two triangles of a quad, as corners in [-1, 1]².
fn quad_corner(i: u32) -> vec2<f32> {
    var corners = array<vec2<f32>, 6>(
        vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, -1.0), vec2<f32>(1.0, 1.0),
        vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, 1.0), vec2<f32>(-1.0, 1.0),
    );
    return corners[i];
}

// Pixels from the viewport centre (y up) to clip space.
fn px_to_clip(px: vec2<f32>) -> vec4<f32> {
    return vec4<f32>(px / (0.5 * view.viewport), 0.0, 1.0);
}

fn world_to_px(world: vec2<f32>) -> vec2<f32> {
    return (world - view.centre) * view.px_per_m;
}

fn srgb_to_linear(c: vec3<f32>) -> vec3<f32> {
    let lo = c / 12.92;
    let hi = pow((c + vec3<f32>(0.055)) / 1.055, vec3<f32>(2.4));
    return select(hi, lo, c <= vec3<f32>(0.04045));
}

// An RGBA8 colour packed little-endian (red in the low byte), sRGB-encoded.
fn decode_colour(packed: u32) -> vec4<f32> {
    let c = unpack4x8unorm(packed);
    if (view.srgb_target == 1u) {
        return vec4<f32>(srgb_to_linear(c.rgb), c.a);
    }
    return c;
}
