//! curvbake curvature lighting in Bevy: the baked `_CURVATURE` glTF attribute as a custom
//! vertex attribute, shaded by a material whose shader imports the WGSL snippet.
//!
//! Written against Bevy 0.16 (not built by curvbake's CI, which has no Bevy dependency). To run:
//! `cargo new curv-demo`, add `bevy = "0.16"`, copy this file to `src/main.rs`, copy
//! `curvature_material.wgsl` to `assets/shaders/`, copy curvbake's
//! `shader_snippets/curvature_lighting.wgsl` next to `src/main.rs`, and bake a model:
//! `curvbake bake model.glb -o assets/model.glb`.

use bevy::{
    gltf::GltfPlugin,
    pbr::{MaterialPipeline, MaterialPipelineKey},
    prelude::*,
    reflect::TypePath,
    render::{
        mesh::{MeshVertexAttribute, MeshVertexBufferLayoutRef},
        render_resource::{
            AsBindGroup, RenderPipelineDescriptor, ShaderRef, ShaderType,
            SpecializedMeshPipelineError, VertexFormat,
        },
    },
};

/// The baked mean curvature H (positive on convex regions), one f32 per vertex. The id only
/// has to be unique among the app's custom attributes.
const ATTRIBUTE_CURVATURE: MeshVertexAttribute =
    MeshVertexAttribute::new("Curvature", 0x6375_7276, VertexFormat::Float32);

/// curvbake's snippet, registered as the importable module `curvbake::lighting`. The snippet
/// itself stays engine-neutral; the import path is added here.
const SNIPPET: &str = include_str!("curvature_lighting.wgsl");

const MATERIAL_SHADER: &str = "shaders/curvature_material.wgsl";

fn main() {
    App::new()
        .add_plugins(
            DefaultPlugins.set(
                // glTF attribute `_CURVATURE` -> mesh attribute ATTRIBUTE_CURVATURE. Bevy's loader
                // compares custom names with one leading underscore stripped (the gltf crate
                // reads `_CURVATURE` as `Semantic::Extras("CURVATURE")`), so register it
                // without the underscore.
                GltfPlugin::default().add_custom_vertex_attribute("CURVATURE", ATTRIBUTE_CURVATURE),
            ),
        )
        .add_plugins(MaterialPlugin::<CurvatureMaterial>::default())
        .add_systems(Startup, (register_snippet, setup))
        .run();
}

/// Keeps the snippet shader alive so `#import curvbake::lighting::...` resolves.
#[derive(Resource)]
struct SnippetShader(#[allow(dead_code)] Handle<Shader>);

fn register_snippet(mut commands: Commands, mut shaders: ResMut<Assets<Shader>>) {
    let source = format!("#define_import_path curvbake::lighting\n\n{SNIPPET}");
    let handle = shaders.add(Shader::from_wgsl(source, "curvature_lighting.wgsl"));
    commands.insert_resource(SnippetShader(handle));
}

fn setup(
    mut commands: Commands,
    asset_server: Res<AssetServer>,
    mut materials: ResMut<Assets<CurvatureMaterial>>,
) {
    // The first primitive of the first mesh of a baked model (it must have NORMAL too).
    let mesh: Handle<Mesh> = asset_server.load(
        GltfAssetLabel::Primitive { mesh: 0, primitive: 0 }.from_asset("model.glb"),
    );
    let to_light = Vec3::new(1.0, 2.0, 3.0).normalize();
    commands.spawn((
        Mesh3d(mesh),
        MeshMaterial3d(materials.add(CurvatureMaterial {
            uniform: CurvatureUniform {
                base_color: Vec4::new(0.9, 0.9, 0.92, 1.0),
                to_light: to_light.extend(0.0),
                light_color: Vec4::splat(1.0),
                ambient_color: Vec4::splat(0.35),
                // curvbake's defaults for scale-free (bbox-normalised) curvature; use the
                // values in the material's glTF extras.curvature_lighting when it has them.
                alpha: 0.5,
                mu: -2.0,
                sigma: 4.0,
                lambda: 0.1,
                gamma: 1.0,
                scale: 1.0,
            },
        })),
    ));
    commands.spawn((
        Camera3d::default(),
        Transform::from_xyz(0.0, 0.5, 3.0).looking_at(Vec3::ZERO, Vec3::Y),
    ));
}

/// The material's uniform block; field order and types match `CurvatureMaterial` in
/// curvature_material.wgsl (encase lays both out by the same WGSL rules).
#[derive(ShaderType, Debug, Clone)]
struct CurvatureUniform {
    base_color: Vec4,
    /// xyz: unit direction from the surface to the light, world space.
    to_light: Vec4,
    light_color: Vec4,
    ambient_color: Vec4,
    alpha: f32,
    mu: f32,
    sigma: f32,
    lambda: f32,
    gamma: f32,
    /// Maps baked values into the units the parameters were tuned in (1: tuned on them).
    scale: f32,
}

#[derive(Asset, TypePath, AsBindGroup, Debug, Clone)]
struct CurvatureMaterial {
    #[uniform(0)]
    uniform: CurvatureUniform,
}

impl Material for CurvatureMaterial {
    fn vertex_shader() -> ShaderRef {
        MATERIAL_SHADER.into()
    }

    fn fragment_shader() -> ShaderRef {
        MATERIAL_SHADER.into()
    }

    /// Position, normal and curvature at shader locations 0, 1, 2 (see `Vertex` in the shader).
    fn specialize(
        _pipeline: &MaterialPipeline<Self>,
        descriptor: &mut RenderPipelineDescriptor,
        layout: &MeshVertexBufferLayoutRef,
        _key: MaterialPipelineKey<Self>,
    ) -> Result<(), SpecializedMeshPipelineError> {
        let vertex_layout = layout.0.get_layout(&[
            Mesh::ATTRIBUTE_POSITION.at_shader_location(0),
            Mesh::ATTRIBUTE_NORMAL.at_shader_location(1),
            ATTRIBUTE_CURVATURE.at_shader_location(2),
        ])?;
        descriptor.vertex.buffers = vec![vertex_layout];
        Ok(())
    }
}
