// Lit surfaces of the rod scene: the tube (with material-frame stripes), its caps and the
// clamp blocks. Blinn–Phong with a hemisphere ambient; output is linear (sRGB target).

// (struct Globals and its binding come from globals.wgsl)

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) color: vec3<f32>,
    @location(3) around: f32,
    @location(4) striped: f32,
};

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) color: vec3<f32>,
    @location(3) around: f32,
    @location(4) striped: f32,
};

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    var out: VertexOut;
    out.clip = globals.clip_from_world * vec4<f32>(v.position, 1.0);
    out.world = v.position;
    out.normal = v.normal;
    out.color = v.color;
    out.around = v.around;
    out.striped = v.striped;
    return out;
}

// Coverage of a band of half-width `hw` around distance 0, anti-aliased over `aa`.
fn band(dist: f32, hw: f32, aa: f32) -> f32 {
    return 1.0 - smoothstep(hw - aa, hw + aa, dist);
}

@fragment
fn fs_main(in: VertexOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    // Derivatives first, in uniform control flow.
    let aa = max(fwidth(in.around), 1e-4);
    let hw = globals.params.x;
    // Stripe A (dark) on the a1 side (around = 0 ≡ 1), stripe B (light) on the −a1 side.
    let dist_a = min(in.around, 1.0 - in.around);
    let dist_b = abs(in.around - 0.5);
    let on = in.striped * globals.params.y;
    var base = in.color;
    // The light stripe is slightly translucent so the colour-by value still shows under it.
    base = mix(base, vec3<f32>(0.012, 0.012, 0.015), band(dist_a, hw, aa) * on);
    base = mix(base, vec3<f32>(0.92, 0.92, 0.88), 0.65 * band(dist_b, hw, aa) * on);

    var n = normalize(in.normal);
    if (!front) {
        n = -n;
    }
    let l = normalize(globals.light_dir.xyz);
    let view = normalize(globals.eye.xyz - in.world);
    let h = normalize(l + view);
    let sky = vec3<f32>(0.55, 0.60, 0.70);
    let ground = vec3<f32>(0.18, 0.16, 0.14);
    let ambient = mix(ground, sky, 0.5 * (n.z + 1.0)) * 0.45;
    let diffuse = max(dot(n, l), 0.0) * 0.75;
    let specular = pow(max(dot(n, h), 0.0), 48.0) * 0.35 * step(0.0, dot(n, l));
    let lit = base * (ambient + diffuse) + vec3<f32>(specular);
    return vec4<f32>(lit, 1.0);
}
