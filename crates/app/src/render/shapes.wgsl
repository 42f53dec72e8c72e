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
    @location(6) ramp: vec4<f32>,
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
    @location(7) ramp: vec4<f32>,
};

// The paper's map: HSV with S = V = 1 and hue (1 − t)·240°, in sextants of 60° (as
// `ColourMap::Paper`).
fn paper(t: f32) -> vec3<f32> {
    let h = (1.0 - clamp(t, 0.0, 1.0)) * 4.0;
    let x = 1.0 - abs(h % 2.0 - 1.0);
    let s = u32(h);
    if (s == 0u) { return vec3<f32>(1.0, x, 0.0); }
    if (s == 1u) { return vec3<f32>(x, 1.0, 0.0); }
    if (s == 2u) { return vec3<f32>(0.0, 1.0, x); }
    return vec3<f32>(0.0, x, 1.0);
}

fn poly5(t: f32, c0: f32, c1: f32, c2: f32, c3: f32, c4: f32, c5: f32) -> f32 {
    return clamp(c0 + t * (c1 + t * (c2 + t * (c3 + t * (c4 + t * c5)))), 0.0, 1.0);
}

// Turbo, by its published polynomial fit (as `ColourMap::Turbo`).
fn turbo(t0: f32) -> vec3<f32> {
    let t = clamp(t0, 0.0, 1.0);
    return vec3<f32>(
        poly5(t, 0.13572138, 4.61539260, -42.66032258, 132.13108234, -152.94239396, 59.28637943),
        poly5(t, 0.09140261, 2.19418839, 4.84296658, -14.18503333, 4.27729857, 2.82956604),
        poly5(t, 0.10667330, 12.64194608, -60.58204836, 110.36276771, -89.90310912, 27.34824973));
}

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
    out.ramp = c.ramp;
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
    // A contour ramp maps the value interpolated along the bar; otherwise the colours mix.
    var fill = mix(v.colour_a, v.colour_b, t);
    let value = mix(v.ramp.x, v.ramp.y, t);
    if (v.ramp.z > 1.5) {
        fill = vec4<f32>(turbo(value), 1.0);
    } else if (v.ramp.z > 0.5) {
        fill = vec4<f32>(paper(value), 1.0);
    }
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
