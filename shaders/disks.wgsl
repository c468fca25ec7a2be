// Particles: one screen-aligned quad per disk, the disk cut out analytically in the fragment
// shader with a one-pixel anti-aliased edge, and an optional darker outline.

struct DiskOut {
    @builtin(position) clip: vec4<f32>,
    // Fragment position relative to the disk centre, pixels.
    @location(0) local_px: vec2<f32>,
    @location(1) radius_px: f32,
    @location(2) colour: vec4<f32>,
};

@vertex
fn vs_disk(
    @builtin(vertex_index) vertex: u32,
    @location(0) centre: vec2<f32>,
    @location(1) radius: f32,
    @location(2) colour: u32,
) -> DiskOut {
    // Disks smaller than a pixel still cover one, so a 100,000-particle specimen stays solid.
    let r_px = max(radius * view.px_per_m, 0.5);
    let local = quad_corner(vertex) * (r_px + 1.0);
    var out: DiskOut;
    out.clip = px_to_clip(world_to_px(centre) + local);
    out.local_px = local;
    out.radius_px = r_px;
    out.colour = decode_colour(colour);
    return out;
}

@fragment
fn fs_disk(in: DiskOut) -> @location(0) vec4<f32> {
    let d = length(in.local_px);
    let coverage = clamp(in.radius_px - d + 0.5, 0.0, 1.0);
    if (coverage <= 0.0) {
        discard;
    }
    var rgb = in.colour.rgb;
    // Outlines only where the disk is wide enough for the fill to dominate inside them; below
    // that a dense specimen would turn grey with rims.
    if (view.outline_px > 0.0 && in.radius_px > 5.0 * view.outline_px) {
        let edge = clamp(d - (in.radius_px - view.outline_px) + 0.5, 0.0, 1.0);
        rgb = mix(rgb, rgb * 0.55, edge);
    }
    return vec4<f32>(rgb, in.colour.a * coverage);
}
