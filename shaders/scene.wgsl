// drape's scene: sky, ground with a subtle grid, the flag (shaded / strain heat-map / mask),
// its planar shadow, a wireframe overlay, the pole and markers, and the strain legend.

struct Globals {
    view_proj: mat4x4<f32>,
    inv_view_proj: mat4x4<f32>,
    shadow: mat4x4<f32>,     // projects world points onto the ground along the light
    eye: vec4<f32>,
    light_dir: vec4<f32>,    // unit vector toward the sun
    // x: tau_c, y: the height the ground is drawn at (just below the real one)
    params: vec4<f32>,
    // x, y: viewport size in pixels
    viewport: vec4<f32>,
    // x: view mode (0 shaded, 1 strain, 2 mask)
    mode: vec4<u32>,
    // The strain legend's bar in pixels from the top-left: x, y (top), width, height
    legend: vec4<f32>,
};

@group(0) @binding(0) var<uniform> g: Globals;
@group(1) @binding(0) var flag_tex: texture_2d<f32>;
@group(1) @binding(1) var flag_sampler: sampler;

const SKY_ZENITH = vec3<f32>(0.20, 0.38, 0.72);
const SKY_HORIZON = vec3<f32>(0.72, 0.82, 0.93);
const GROUND_NEAR = vec3<f32>(0.42, 0.47, 0.36);
const SUN = vec3<f32>(1.0, 0.96, 0.88);

fn is_mask() -> bool {
    return g.mode.x == 2u;
}

fn sky_colour(dir: vec3<f32>) -> vec3<f32> {
    let up = clamp(dir.y, -1.0, 1.0);
    let t = sqrt(clamp(up, 0.0, 1.0));
    var c = mix(SKY_HORIZON, SKY_ZENITH, t);
    // A soft glow around the sun: sun^64 by squaring, cheap on a CPU rasteriser.
    var sun = max(dot(dir, g.light_dir.xyz), 0.0);
    sun = sun * sun;
    sun = sun * sun;
    sun = sun * sun;
    sun = sun * sun;
    sun = sun * sun;
    sun = sun * sun;
    c += SUN * 0.25 * sun;
    if (up < 0.0) {
        c = mix(SKY_HORIZON, GROUND_NEAR * 0.8, clamp(-up * 4.0, 0.0, 1.0));
    }
    return c;
}

// ---- Sky: a full-screen triangle behind everything ----
struct SkyOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) dir: vec3<f32>,
};

// Drawn last, at the far plane, so only pixels nothing else covered are shaded. The view
// direction of a pinhole camera is affine in screen position, so it is computed per vertex.
@vertex
fn vs_sky(@builtin(vertex_index) i: u32) -> SkyOut {
    let p = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u)) * 2.0 - 1.0;
    let near = g.inv_view_proj * vec4<f32>(p, 0.0, 1.0);
    let far = g.inv_view_proj * vec4<f32>(p, 1.0, 1.0);
    var o: SkyOut;
    o.clip = vec4<f32>(p, 1.0, 1.0);
    o.dir = far.xyz / far.w - near.xyz / near.w;
    return o;
}

@fragment
fn fs_sky(in: SkyOut) -> @location(0) vec4<f32> {
    if (is_mask()) {
        return vec4<f32>(0.0, 0.0, 0.0, 1.0);
    }
    return vec4<f32>(sky_colour(normalize(in.dir)), 1.0);
}

// ---- Ground: a large quad with a fading grid ----
struct GroundOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
};

@vertex
fn vs_ground(@builtin(vertex_index) i: u32) -> GroundOut {
    let corners = array<vec2<f32>, 6>(
        vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, -1.0), vec2<f32>(1.0, 1.0),
        vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, 1.0), vec2<f32>(-1.0, 1.0));
    let c = corners[i] * 60.0;
    let world = vec3<f32>(c.x, g.params.y, c.y);
    var o: GroundOut;
    o.clip = g.view_proj * vec4<f32>(world, 1.0);
    o.world = world;
    return o;
}

// 1 on a grid line of `spacing`, fading to 0 a pixel away (`w` = fwidth of coord / spacing).
fn grid_line(coord: vec2<f32>, w: vec2<f32>) -> f32 {
    let d = abs(fract(coord - 0.5) - 0.5) / max(w, vec2<f32>(1e-4));
    return 1.0 - min(min(d.x, d.y), 1.0);
}

@fragment
fn fs_ground(in: GroundOut) -> @location(0) vec4<f32> {
    if (is_mask()) {
        return vec4<f32>(0.0, 0.0, 0.0, 1.0);
    }
    let fine = in.world.xz * 2.0;
    let w = fwidth(fine);
    let lines = max(grid_line(fine, w) * 0.55, grid_line(fine * 0.2, w * 0.2));
    var c = GROUND_NEAR * (0.85 + 0.15 * g.light_dir.y);
    c = mix(c, c * 0.72, lines * 0.6);
    let dist = length(in.world.xz - g.eye.xz);
    let fog = clamp((dist - 6.0) / 40.0, 0.0, 1.0);
    c = mix(c, SKY_HORIZON, fog);
    return vec4<f32>(c, 1.0);
}

// ---- The cloth ----
struct ClothIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) strain: f32,
};

struct ClothOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) strain: f32,
};

@vertex
fn vs_cloth(v: ClothIn) -> ClothOut {
    var o: ClothOut;
    o.clip = g.view_proj * vec4<f32>(v.position, 1.0);
    o.world = v.position;
    o.normal = v.normal;
    o.uv = v.uv;
    o.strain = v.strain;
    return o;
}

// Cool blue at rest, green, yellow at tau_c, red at twice tau_c and beyond.
fn strain_colour(strain: f32, tau_c: f32) -> vec3<f32> {
    let s = clamp(strain / max(tau_c, 1e-6), 0.0, 2.0);
    let blue = vec3<f32>(0.10, 0.30, 0.85);
    let green = vec3<f32>(0.15, 0.70, 0.35);
    let yellow = vec3<f32>(1.00, 0.85, 0.15);
    let red = vec3<f32>(0.90, 0.08, 0.06);
    if (s < 0.5) { return mix(blue, green, s * 2.0); }
    if (s < 1.0) { return mix(green, yellow, (s - 0.5) * 2.0); }
    return mix(yellow, red, s - 1.0);
}

fn lit(albedo: vec3<f32>, n_in: vec3<f32>, world: vec3<f32>, shininess: f32, spec: f32) -> vec3<f32> {
    let n = normalize(n_in);
    let l = g.light_dir.xyz;
    let v = normalize(g.eye.xyz - world);
    let diffuse = max(dot(n, l), 0.0);
    // Hemisphere ambient: sky from above, ground bounce from below.
    let ambient = mix(GROUND_NEAR * 0.5, SKY_HORIZON, n.y * 0.5 + 0.5) * 0.45;
    let h = normalize(l + v);
    let specular = spec * pow(max(dot(n, h), 0.0), shininess) * step(0.0, dot(n, l));
    return albedo * (ambient + SUN * diffuse * 0.85) + SUN * specular;
}

@fragment
fn fs_cloth(in: ClothOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    let mode = g.mode.x;
    if (mode == 2u) {
        return vec4<f32>(1.0, 1.0, 1.0, 1.0);
    }
    // Two-sided lighting: the back face is lit with the flipped normal.
    var n = normalize(in.normal);
    if (!front) { n = -n; }
    var albedo = textureSample(flag_tex, flag_sampler, in.uv).rgb;
    if (mode == 1u) {
        albedo = strain_colour(in.strain, g.params.x);
    }
    // Light through the cloth: a little of the sun reaches the side facing away.
    let through = max(dot(-n, g.light_dir.xyz), 0.0) * 0.25;
    let c = lit(albedo, n, in.world, 24.0, 0.06) + albedo * SUN * through;
    return vec4<f32>(c, 1.0);
}

// ---- Planar shadow of the cloth on the ground ----
@vertex
fn vs_shadow(v: ClothIn) -> @builtin(position) vec4<f32> {
    let p = g.shadow * vec4<f32>(v.position, 1.0);
    return g.view_proj * vec4<f32>(p.xyz / p.w, 1.0);
}

@fragment
fn fs_shadow() -> @location(0) vec4<f32> {
    if (is_mask()) {
        discard;
    }
    return vec4<f32>(0.05, 0.07, 0.04, 0.38);
}

// ---- Wireframe overlay ----
@vertex
fn vs_lines(v: ClothIn) -> @builtin(position) vec4<f32> {
    var clip = g.view_proj * vec4<f32>(v.position, 1.0);
    clip.z -= 0.0004 * clip.w; // Drawn just in front of the surface it outlines.
    return clip;
}

@fragment
fn fs_lines() -> @location(0) vec4<f32> {
    return vec4<f32>(0.04, 0.05, 0.08, 0.85);
}

// ---- Solid meshes: pole, finial, markers of S (instanced) ----
struct SolidIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) m0: vec4<f32>,
    @location(3) m1: vec4<f32>,
    @location(4) m2: vec4<f32>,
    @location(5) m3: vec4<f32>,
    @location(6) colour: vec4<f32>,
};

struct SolidOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) colour: vec4<f32>,
};

@vertex
fn vs_solid(v: SolidIn) -> SolidOut {
    let model = mat4x4<f32>(v.m0, v.m1, v.m2, v.m3);
    let world = model * vec4<f32>(v.position, 1.0);
    var o: SolidOut;
    o.clip = g.view_proj * world;
    o.world = world.xyz;
    // Models are scales and translations, so the inverse-transpose is the inverse scale.
    let inv_scale = vec3<f32>(1.0 / length(v.m0.xyz), 1.0 / length(v.m1.xyz), 1.0 / length(v.m2.xyz));
    o.normal = normalize(v.normal * inv_scale);
    o.colour = v.colour;
    return o;
}

@fragment
fn fs_solid(in: SolidOut) -> @location(0) vec4<f32> {
    if (g.mode.x == 2u) {
        discard;
    }
    return vec4<f32>(lit(in.colour.rgb, in.normal, in.world, 48.0, 0.35), in.colour.a);
}

// ---- Strain legend: a colour bar in the bottom-right corner ----
struct LegendOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) t: f32,
};

@vertex
fn vs_legend(@builtin(vertex_index) i: u32) -> LegendOut {
    let corners = array<vec2<f32>, 6>(
        vec2<f32>(0.0, 0.0), vec2<f32>(1.0, 0.0), vec2<f32>(1.0, 1.0),
        vec2<f32>(0.0, 0.0), vec2<f32>(1.0, 1.0), vec2<f32>(0.0, 1.0));
    let c = corners[i];
    let size = g.viewport.xy;
    // The bar's rectangle comes from the one layout the labels use too (LegendLayout).
    let l = g.legend;
    let px = vec2<f32>(l.x + c.x * l.z, l.y + l.w - c.y * l.w);
    var o: LegendOut;
    o.clip = vec4<f32>(px.x / size.x * 2.0 - 1.0, 1.0 - px.y / size.y * 2.0, 0.0, 1.0);
    o.t = c.x;
    return o;
}

@fragment
fn fs_legend(in: LegendOut) -> @location(0) vec4<f32> {
    let tau = g.params.x;
    var c = strain_colour(in.t * 2.0 * tau, tau);
    // Ticks at 0, tau_c and 2 tau_c.
    let px = in.t * g.legend.z;
    let mid = abs(px - g.legend.z * 0.5);
    if (mid < 1.0 || px < 1.5 || px > g.legend.z - 1.5) {
        c = vec3<f32>(1.0);
    }
    return vec4<f32>(c, 1.0);
}
