// The per-frame uniforms shared by every pipeline; prepended to each shader's source.

struct Globals {
    clip_from_world: mat4x4<f32>,
    eye: vec4<f32>,
    // xyz: direction toward the key light (unit).
    light_dir: vec4<f32>,
    // x: stripe half-width (fraction of a turn), y: stripes on (1) / off (0).
    params: vec4<f32>,
};

@group(0) @binding(0) var<uniform> globals: Globals;

