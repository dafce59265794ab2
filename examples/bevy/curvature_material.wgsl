// Bevy material shader for curvbake curvature lighting (see curvature_material.rs). The model's
// functions come from curvbake's snippet, registered as `curvbake::lighting`.

#import bevy_pbr::mesh_functions::{get_world_from_local, mesh_position_local_to_clip, mesh_normal_local_to_world}
#import curvbake::lighting::{CurvLightingParams, curv_from_baked, curv_shade}

struct CurvatureMaterial {
    base_color: vec4<f32>,
    to_light: vec4<f32>,
    light_color: vec4<f32>,
    ambient_color: vec4<f32>,
    alpha: f32,
    mu: f32,
    sigma: f32,
    lambda: f32,
    gamma: f32,
    scale: f32,
}

@group(#{MATERIAL_BIND_GROUP}) @binding(0) var<uniform> material: CurvatureMaterial;

struct Vertex {
    @builtin(instance_index) instance_index: u32,
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) curvature: f32,
}

struct VertexOutput {
    @builtin(position) clip_position: vec4<f32>,
    @location(0) world_normal: vec3<f32>,
    // The baked H; C = curv_from_baked(H, scale) is linear in H, so interpolating H is exact.
    @location(1) curvature: f32,
}

@vertex
fn vertex(v: Vertex) -> VertexOutput {
    var out: VertexOutput;
    out.clip_position = mesh_position_local_to_clip(get_world_from_local(v.instance_index), vec4<f32>(v.position, 1.0));
    out.world_normal = mesh_normal_local_to_world(v.normal, v.instance_index);
    out.curvature = v.curvature;
    return out;
}

@fragment
fn fragment(in: VertexOutput) -> @location(0) vec4<f32> {
    let c = curv_from_baked(in.curvature, material.scale);
    let p = CurvLightingParams(material.alpha, material.mu, material.sigma, material.lambda, material.gamma);
    let albedo = material.base_color.rgb;
    let rgb = curv_shade(
        c,
        normalize(in.world_normal),
        material.to_light.xyz,
        material.ambient_color.rgb * albedo,
        material.light_color.rgb * albedo,
        vec3<f32>(0.0),
        p,
    );
    return vec4<f32>(rgb, material.base_color.a);
}
