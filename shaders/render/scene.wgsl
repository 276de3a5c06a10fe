// lift render: instanced unit primitives (box, sphere, cylinder, ground grid) lit by one
// directional light. Each instance carries its rotation columns with the translation in w, its
// per-axis scale and its colour; colour alpha 2 marks the ground, drawn as a checkerboard.

struct CameraUniform {
    view_proj: mat4x4<f32>,
    // xyz: direction towards the light (unit), w: ambient share.
    light: vec4<f32>,
    eye: vec4<f32>,
};

@group(0) @binding(0) var<uniform> cam: CameraUniform;

struct VsIn {
    @location(0) pos: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) r0: vec4<f32>,
    @location(3) r1: vec4<f32>,
    @location(4) r2: vec4<f32>,
    @location(5) scale: vec4<f32>,
    @location(6) color: vec4<f32>,
};

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) color: vec4<f32>,
};

@vertex
fn vs(v: VsIn) -> VsOut {
    let rot = mat3x3<f32>(v.r0.xyz, v.r1.xyz, v.r2.xyz);
    let t = vec3<f32>(v.r0.w, v.r1.w, v.r2.w);
    let world = rot * (v.pos * v.scale.xyz) + t;
    var out: VsOut;
    out.clip = cam.view_proj * vec4<f32>(world, 1.0);
    out.world = world;
    // Normals of a scaled primitive: divide by the scale, then rotate.
    out.normal = rot * (v.normal / v.scale.xyz);
    out.color = v.color;
    return out;
}

@fragment
fn fs(in: VsOut) -> @location(0) vec4<f32> {
    let n = normalize(in.normal);
    var base = in.color.rgb;
    if in.color.a > 1.5 {
        // Ground: 0.5 m checkerboard.
        let c = floor(in.world.x * 2.0) + floor(in.world.y * 2.0);
        let odd = c - 2.0 * floor(c * 0.5);
        base = mix(vec3<f32>(0.62, 0.64, 0.66), vec3<f32>(0.78, 0.8, 0.82), odd);
    }
    let diffuse = max(dot(n, cam.light.xyz), 0.0);
    let shade = cam.light.w + (1.0 - cam.light.w) * diffuse;
    return vec4<f32>(base * shade, 1.0);
}
