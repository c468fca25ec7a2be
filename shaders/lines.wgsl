// Lines of a width in pixels, whatever the zoom: bonds, crack marks, joint traces, walls. One
// quad per segment, expanded across its direction in pixel space, with anti-aliased sides and
// ends. A segment shorter than its minimum length in pixels is stretched about its midpoint, so
// a crack on a 100,000-particle specimen is still a visible mark.

struct LineOut {
    @builtin(position) clip: vec4<f32>,
    // Distance from the centre line (across) and from the midpoint (along), pixels.
    @location(0) offset_px: vec2<f32>,
    // Half width and half length, pixels.
    @location(1) half_px: vec2<f32>,
    @location(2) colour: vec4<f32>,
};

@vertex
fn vs_line(
    @builtin(vertex_index) vertex: u32,
    @location(0) p0: vec2<f32>,
    @location(1) p1: vec2<f32>,
    @location(2) width_px: f32,
    @location(3) min_length_px: f32,
    @location(4) colour: u32,
) -> LineOut {
    let a = world_to_px(p0);
    let b = world_to_px(p1);
    let d = b - a;
    let len = length(d);
    var dir = vec2<f32>(1.0, 0.0);
    if (len > 1e-6) {
        dir = d / len;
    }
    let normal = vec2<f32>(-dir.y, dir.x);
    let half_len = 0.5 * max(len, min_length_px);
    let half_width = 0.5 * width_px;
    // One pixel of fringe on every side for the anti-aliased edge.
    let c = quad_corner(vertex);
    let along = c.x * (half_len + 1.0);
    let across = c.y * (half_width + 1.0);
    var out: LineOut;
    out.clip = px_to_clip(0.5 * (a + b) + dir * along + normal * across);
    out.offset_px = vec2<f32>(across, along);
    out.half_px = vec2<f32>(half_width, half_len);
    out.colour = decode_colour(colour);
    return out;
}

@fragment
fn fs_line(in: LineOut) -> @location(0) vec4<f32> {
    // Lines thinner than a pixel fade rather than vanish or alias.
    let half_w = max(in.half_px.x, 0.5);
    let across = clamp(half_w - abs(in.offset_px.x) + 0.5, 0.0, 1.0) * min(1.0, 2.0 * in.half_px.x);
    let along = clamp(in.half_px.y - abs(in.offset_px.y) + 0.5, 0.0, 1.0);
    let coverage = across * along;
    if (coverage <= 0.0) {
        discard;
    }
    return vec4<f32>(in.colour.rgb, in.colour.a * coverage);
}
