// Instanced signed-distance capsules (a segment with a radius; a circle when both ends meet), with an
// antialiased edge and outline, coloured along the segment; and plain vertex-coloured triangles.
// Everything is given in pixels and mapped to clip space with the viewport size.

struct View { size: vec2<f32>, _pad: vec2<f32> };
@group(0) @binding(0) var<uniform> view: View;

fn to_clip(p: vec2<f32>) -> vec4<f32> {
    return vec4<f32>(p.x / view.size.x * 2.0 - 1.0, 1.0 - p.y / view.size.y * 2.0, 0.0, 1.0);
}

struct Capsule {
    @location(0) a: vec2<f32>,
    @location(1) b: vec2<f32>,
    @location(2) radius_outline: vec2<f32>,
    @location(3) colour_a: vec4<f32>,
    @location(4) colour_b: vec4<f32>,
    @location(5) outline: vec4<f32>,
};

struct CapsuleOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) pixel: vec2<f32>,
    @location(1) a: vec2<f32>,
    @location(2) b: vec2<f32>,
    @location(3) radius_outline: vec2<f32>,
    @location(4) colour_a: vec4<f32>,
    @location(5) colour_b: vec4<f32>,
    @location(6) outline: vec4<f32>,
};

@vertex
fn capsule_vs(@builtin(vertex_index) i: u32, c: Capsule) -> CapsuleOut {
    // The quad around the segment, grown by the radius and one pixel of antialiasing.
    let grow = c.radius_outline.x + 1.5;
    var dir = c.b - c.a;
    let len = length(dir);
    if (len < 1e-6) { dir = vec2<f32>(1.0, 0.0); } else { dir = dir / len; }
    let n = vec2<f32>(-dir.y, dir.x);
    var corners = array<vec2<f32>, 6>(
        vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, -1.0), vec2<f32>(1.0, 1.0),
        vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, 1.0), vec2<f32>(-1.0, 1.0));
    let k = corners[i];
    let along = select(c.a - dir * grow, c.b + dir * grow, k.x > 0.0);
    let p = along + n * (k.y * grow);
    var out: CapsuleOut;
    out.clip = to_clip(p);
    out.pixel = p;
    out.a = c.a;
    out.b = c.b;
    out.radius_outline = c.radius_outline;
    out.colour_a = c.colour_a;
    out.colour_b = c.colour_b;
    out.outline = c.outline;
    return out;
}

@fragment
fn capsule_fs(v: CapsuleOut) -> @location(0) vec4<f32> {
    let ab = v.b - v.a;
    let l2 = dot(ab, ab);
    var t = 0.0;
    if (l2 > 1e-12) { t = clamp(dot(v.pixel - v.a, ab) / l2, 0.0, 1.0); }
    let d = length(v.pixel - (v.a + ab * t));
    let r = v.radius_outline.x;
    let w = v.radius_outline.y;
    let fill = mix(v.colour_a, v.colour_b, t);
    let inside = clamp(r - d + 0.5, 0.0, 1.0);
    var colour = fill;
    if (w > 0.0) {
        let core = clamp(r - w - d + 0.5, 0.0, 1.0);
        colour = mix(v.outline, fill, core);
    }
    return vec4<f32>(colour.rgb, colour.a * inside);
}

struct TriIn { @location(0) p: vec2<f32>, @location(1) colour: vec4<f32> };
struct TriOut { @builtin(position) clip: vec4<f32>, @location(0) colour: vec4<f32> };

@vertex
fn tri_vs(v: TriIn) -> TriOut {
    var out: TriOut;
    out.clip = to_clip(v.p);
    out.colour = v.colour;
    return out;
}

@fragment
fn tri_fs(v: TriOut) -> @location(0) vec4<f32> {
    return v.colour;
}
