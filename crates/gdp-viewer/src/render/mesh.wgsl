// The face: Lambert + soft specular, two-sided (back faces darkened), gamma-encoded when the target
// is not an sRGB format. A second entry point draws the wireframe overlay.

struct Uniforms {
    view_proj: mat4x4<f32>,
    eye: vec4<f32>,
    // x: 1 = encode gamma in the shader (non-sRGB target); y: wireframe darkness
    params: vec4<f32>,
};

@group(0) @binding(0) var<uniform> u: Uniforms;

struct VsIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) color: vec3<f32>,
};

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) color: vec3<f32>,
};

@vertex
fn vs_main(v: VsIn) -> VsOut {
    var o: VsOut;
    o.clip = u.view_proj * vec4<f32>(v.position, 1.0);
    o.world = v.position;
    o.normal = v.normal;
    o.color = v.color;
    return o;
}

fn encode(c: vec3<f32>) -> vec3<f32> {
    if (u.params.x > 0.5) {
        return pow(c, vec3<f32>(1.0 / 2.2));
    }
    return c;
}

@fragment
fn fs_main(v: VsOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    var n = normalize(v.normal);
    let to_eye = normalize(u.eye.xyz - v.world);
    if (!front) {
        n = -n;
    }
    let key = normalize(to_eye + vec3<f32>(0.35, 0.45, 0.0));
    let fill = normalize(vec3<f32>(-0.6, 0.1, 0.5));
    let diffuse = max(dot(n, key), 0.0) * 0.85 + max(dot(n, fill), 0.0) * 0.2;
    let h = normalize(key + to_eye);
    let spec = pow(max(dot(n, h), 0.0), 40.0) * 0.12;
    var c = v.color * (0.10 + diffuse) + vec3<f32>(spec);
    if (!front) {
        c = v.color * 0.25;
    }
    return vec4<f32>(encode(c), 1.0);
}

@fragment
fn fs_lines(v: VsOut) -> @location(0) vec4<f32> {
    return vec4<f32>(encode(vec3<f32>(0.05, 0.05, 0.07)), u.params.y);
}
