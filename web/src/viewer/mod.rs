//! The three-d view on the page's canvas: the points (coloured by RGB or by a head's weights), the
//! predicted and the demonstrated gripper poses, the scene bounds and optionally the votes of the
//! highest-weighted points, and for dense control the gripper's path so far and the step's direction
//! of motion as an arrow, all drawn through one frame transform (the identity, or a dropped scan's
//! fit undone to show it in its own frame). The page feeds it plain numbers and asks for a frame when
//! something changed (data, camera or size); it never redraws on its own.

mod shapes;

use shapes::{
    approach_axis, arrow, balls, box_edges, colours, gripper_from, gripper_parts, polyline, rods,
};
use three_d::{
    AmbientLight, Camera, ClearState, ColorMaterial, Context, CpuMaterial, CpuMesh,
    DirectionalLight, Gm, InnerSpace, InstancedMesh, Instances, Mat4, PhysicalMaterial,
    RenderTarget, SquareMatrix, Srgba, Vec3, Viewport, degrees,
};
use wasm_bindgen::JsCast;
use wasm_bindgen::prelude::*;
use web_sys::{HtmlCanvasElement, WebGl2RenderingContext};

/// Radius of a point's ball (metres).
const POINT_RADIUS: f32 = 0.006;
/// Radius of a bounds edge and a vote (metres).
const LINE_RADIUS: f32 = 0.0015;
const PREDICTED: Srgba = Srgba::new(242, 120, 36, 255);
const TRUTH: Srgba = Srgba::new(34, 170, 90, 255);
const BOUNDS: Srgba = Srgba::new(120, 120, 130, 255);
const VOTES: Srgba = Srgba::new(214, 39, 40, 255);
const PATH: Srgba = Srgba::new(31, 119, 180, 255);
const DIRECTION: Srgba = Srgba::new(148, 103, 189, 255);
/// Radius of the path's rods (metres); its stops are balls of twice this.
const PATH_RADIUS: f32 = 0.002;
/// The view the page opens with: from the front, above the table, as RLBench's front camera.
const HOME_POSITION: [f32; 3] = [1.75, -0.95, 1.95];
const HOME_TARGET: [f32; 3] = [0.15, 0.0, 0.85];

type Solids<M> = Option<Gm<InstancedMesh, M>>;

/// The viewer of one canvas.
#[wasm_bindgen]
pub struct Viewer {
    context: Context,
    camera: Camera,
    ball: CpuMesh,
    cube: CpuMesh,
    cylinder: CpuMesh,
    cone: CpuMesh,
    points: Solids<ColorMaterial>,
    /// The points' ball transforms, kept to recolour without rebuilding them.
    point_transforms: Vec<Mat4>,
    lines: Solids<ColorMaterial>,
    votes: Solids<ColorMaterial>,
    /// The gripper's path: its rods and its stops.
    path: Vec<Gm<InstancedMesh, ColorMaterial>>,
    /// The direction of motion: shaft and head.
    arrow: Vec<Gm<InstancedMesh, PhysicalMaterial>>,
    predicted: Vec<Gm<InstancedMesh, PhysicalMaterial>>,
    truth: Vec<Gm<InstancedMesh, PhysicalMaterial>>,
    /// World to drawn coordinates, applied to everything drawn.
    frame: Mat4,
    width: u32,
    height: u32,
}

fn err(what: &str, e: impl std::fmt::Debug) -> JsError {
    JsError::new(&format!("{what}: {e:?}"))
}

fn vec3(p: [f32; 3]) -> Vec3 {
    Vec3::new(p[0], p[1], p[2])
}

#[wasm_bindgen]
impl Viewer {
    /// A viewer drawing into `canvas` with WebGL2.
    #[wasm_bindgen(constructor)]
    pub fn new(canvas: HtmlCanvasElement) -> Result<Viewer, JsError> {
        let options = js_sys::Object::new();
        for (key, value) in [("antialias", true), ("preserveDrawingBuffer", true)] {
            js_sys::Reflect::set(&options, &key.into(), &value.into())
                .map_err(|e| err("WebGL2 options", e))?;
        }
        let gl = canvas
            .get_context_with_context_options("webgl2", &options)
            .map_err(|e| err("WebGL2", e))?
            .ok_or_else(|| JsError::new("this browser gives no WebGL2 context for the view"))?
            .dyn_into::<WebGl2RenderingContext>()
            .map_err(|e| err("WebGL2", e))?;
        let gl = three_d::context::Context::from_webgl2_context(gl);
        // three-d takes its GL context in an `Arc`; on the web there is one thread.
        #[allow(clippy::arc_with_non_send_sync)]
        let gl = std::sync::Arc::new(gl);
        let context = Context::from_gl_context(gl).map_err(|e| err("three-d", e))?;
        let (width, height) = (canvas.width().max(1), canvas.height().max(1));
        let camera = Camera::new_perspective(
            Viewport::new_at_origo(width, height),
            vec3(HOME_POSITION),
            vec3(HOME_TARGET),
            Vec3::unit_z(),
            degrees(40.0),
            0.01,
            20.0,
        );
        Ok(Viewer {
            context,
            camera,
            ball: CpuMesh::sphere(6),
            cube: CpuMesh::cube(),
            cylinder: CpuMesh::cylinder(8),
            cone: CpuMesh::cone(12),
            points: None,
            point_transforms: Vec::new(),
            lines: None,
            votes: None,
            path: Vec::new(),
            arrow: Vec::new(),
            predicted: Vec::new(),
            truth: Vec::new(),
            frame: Mat4::identity(),
            width,
            height,
        })
    }

    fn flat(
        &self,
        mesh: &CpuMesh,
        transformations: Vec<Mat4>,
        colors: Option<Vec<Srgba>>,
        color: Srgba,
    ) -> Solids<ColorMaterial> {
        if transformations.is_empty() {
            return None;
        }
        let instances = Instances { transformations, texture_transformations: None, colors };
        let material = ColorMaterial { color, ..Default::default() };
        let mut solids = InstancedMesh::new(&self.context, &instances, mesh);
        solids.set_transformation(self.frame);
        Some(Gm::new(solids, material))
    }

    fn shaded(
        &self,
        mesh: &CpuMesh,
        transformations: Vec<Mat4>,
        color: Srgba,
    ) -> Option<Gm<InstancedMesh, PhysicalMaterial>> {
        if transformations.is_empty() {
            return None;
        }
        let instances = Instances { transformations, texture_transformations: None, colors: None };
        let material = PhysicalMaterial::new_opaque(
            &self.context,
            &CpuMaterial { albedo: color, roughness: 0.6, ..Default::default() },
        );
        let mut solids = InstancedMesh::new(&self.context, &instances, mesh);
        solids.set_transformation(self.frame);
        Some(Gm::new(solids, material))
    }

    /// The points (`xyz`, world metres) and their colours (`rgb`, 8-bit).
    ///
    /// # Shapes
    /// `xyz: [N * 3]`, `rgb: [N * 3]`
    #[wasm_bindgen(js_name = setPoints)]
    pub fn set_points(&mut self, xyz: &[f32], rgb: &[u8]) -> Result<(), JsError> {
        if xyz.len() != rgb.len() || !xyz.len().is_multiple_of(3) {
            return Err(JsError::new(&format!(
                "setPoints: {} coordinates and {} colour bytes (need 3 of each per point)",
                xyz.len(),
                rgb.len()
            )));
        }
        self.point_transforms = balls(xyz, POINT_RADIUS);
        self.points =
            self.flat(&self.ball, self.point_transforms.clone(), Some(colours(rgb)), Srgba::WHITE);
        Ok(())
    }

    /// New colours for the points already set (same count).
    ///
    /// # Shapes
    /// `rgb: [N * 3]`
    #[wasm_bindgen(js_name = setColors)]
    pub fn set_colors(&mut self, rgb: &[u8]) -> Result<(), JsError> {
        let Some(points) = self.points.as_mut() else {
            return Ok(());
        };
        let count = self.point_transforms.len();
        if rgb.len() != count * 3 {
            return Err(JsError::new(&format!(
                "setColors: {} colour bytes for {count} points",
                rgb.len()
            )));
        }
        points.geometry.set_instances(&Instances {
            transformations: self.point_transforms.clone(),
            texture_transformations: None,
            colors: Some(colours(rgb)),
        });
        Ok(())
    }

    /// The predicted and the demonstrated gripper, each `[x, y, z, qx, qy, qz, qw, open]` or empty
    /// for none.
    #[wasm_bindgen(js_name = setGrippers)]
    pub fn set_grippers(&mut self, predicted: &[f64], truth: &[f64]) {
        self.predicted = self.gripper(predicted, PREDICTED);
        self.truth = self.gripper(truth, TRUTH);
    }

    fn gripper(&self, values: &[f64], color: Srgba) -> Vec<Gm<InstancedMesh, PhysicalMaterial>> {
        let Some(gripper) = gripper_from(values) else {
            return Vec::new();
        };
        let parts = self.shaded(&self.cube, gripper_parts(&gripper), color);
        let axis =
            approach_axis(&gripper).and_then(|axis| self.shaded(&self.cylinder, vec![axis], color));
        parts.into_iter().chain(axis).collect()
    }

    /// The scene bounds' box.
    #[wasm_bindgen(js_name = setBounds)]
    pub fn set_bounds(&mut self, min: &[f64], max: &[f64]) {
        self.lines = match (<[f64; 3]>::try_from(min), <[f64; 3]>::try_from(max)) {
            (Ok(min), Ok(max)) => {
                self.flat(&self.cylinder, rods(&box_edges(min, max), LINE_RADIUS), None, BOUNDS)
            }
            _ => None,
        };
    }

    /// Vote segments `[point, target]` as sixes of world coordinates; empty to hide them.
    ///
    /// # Shapes
    /// `segments: [M * 6]`
    #[wasm_bindgen(js_name = setVotes)]
    pub fn set_votes(&mut self, segments: &[f32]) {
        self.votes = self.flat(&self.cylinder, rods(segments, LINE_RADIUS * 0.8), None, VOTES);
    }

    /// The gripper's path: a polyline through its positions (world metres) with a small ball at
    /// each; empty to hide it. Returns how many positions are drawn.
    ///
    /// # Shapes
    /// `xyz: [P * 3]`
    #[wasm_bindgen(js_name = setPath)]
    pub fn set_path(&mut self, xyz: &[f32]) -> Result<u32, JsError> {
        if !xyz.len().is_multiple_of(3) {
            return Err(JsError::new(&format!(
                "setPath: {} coordinates (need 3 per position)",
                xyz.len()
            )));
        }
        let segments = self.flat(&self.cylinder, rods(&polyline(xyz), PATH_RADIUS), None, PATH);
        let stops = self.flat(&self.ball, balls(xyz, PATH_RADIUS * 2.0), None, PATH);
        self.path = segments.into_iter().chain(stops).collect();
        Ok((xyz.len() / 3) as u32)
    }

    /// The direction of motion as an arrow of `length` metres from `from` (world metres) along
    /// `direction` (any length); a zero direction, or empty arrays, hides it.
    ///
    /// # Shapes
    /// `from: [3]`, `direction: [3]`
    #[wasm_bindgen(js_name = setDirection)]
    pub fn set_direction(&mut self, from: &[f64], direction: &[f64], length: f32) {
        let parts = match (<[f64; 3]>::try_from(from), <[f64; 3]>::try_from(direction)) {
            (Ok(from), Ok(direction)) => arrow(from, direction, length),
            _ => None,
        };
        self.arrow = parts
            .map(|[shaft, head]| {
                let shaft = self.shaded(&self.cylinder, vec![shaft], DIRECTION);
                let head = self.shaded(&self.cone, vec![head], DIRECTION);
                shaft.into_iter().chain(head).collect()
            })
            .unwrap_or_default();
    }

    /// The transform from world to drawn coordinates for everything, set and to be set: a 4 x 4
    /// matrix, column-major (16 values), or none for the identity.
    #[wasm_bindgen(js_name = setFrame)]
    pub fn set_frame(&mut self, matrix: &[f64]) -> Result<(), JsError> {
        self.frame = match matrix.len() {
            0 => Mat4::identity(),
            // cgmath's arrays are columns, as the matrix comes.
            16 => Mat4::from(std::array::from_fn::<[f32; 4], 4, _>(|c| {
                std::array::from_fn(|r| matrix[c * 4 + r] as f32)
            })),
            n => return Err(JsError::new(&format!("setFrame: {n} values (need 16, or none)"))),
        };
        let frame = self.frame;
        for solids in [&mut self.points, &mut self.lines, &mut self.votes].into_iter().flatten() {
            solids.geometry.set_transformation(frame);
        }
        for solid in self.predicted.iter_mut().chain(&mut self.truth).chain(&mut self.arrow) {
            solid.geometry.set_transformation(frame);
        }
        for solid in &mut self.path {
            solid.geometry.set_transformation(frame);
        }
        Ok(())
    }

    /// The canvas's drawing-buffer size in pixels.
    pub fn resize(&mut self, width: u32, height: u32) {
        self.width = width.max(1);
        self.height = height.max(1);
        self.camera.set_viewport(Viewport::new_at_origo(self.width, self.height));
    }

    /// Orbits about the target by a pointer drag of `dx, dy` pixels.
    pub fn orbit(&mut self, dx: f32, dy: f32) {
        let target = self.camera.target();
        self.camera.rotate_around_with_fixed_up(target, -dx * 0.01, dy * 0.01);
    }

    /// Pans the camera and its target by a drag of `dx, dy` pixels.
    pub fn pan(&mut self, dx: f32, dy: f32) {
        let distance = (self.camera.position() - self.camera.target()).magnitude();
        let scale = distance * 0.0015;
        let change = self.camera.right_direction() * (-dx * scale)
            + self.camera.up_orthogonal() * (dy * scale);
        self.camera.translate(change);
    }

    /// Zooms towards the target by a wheel of `delta` (positive: away).
    pub fn zoom(&mut self, delta: f32) {
        let target = self.camera.target();
        self.camera.zoom_towards(target, -delta * 0.001, 0.1, 10.0);
    }

    /// Back to the opening view.
    #[wasm_bindgen(js_name = resetView)]
    pub fn reset_view(&mut self) {
        self.camera.set_view(vec3(HOME_POSITION), vec3(HOME_TARGET), Vec3::unit_z());
    }

    /// Draws one frame.
    pub fn render(&self) {
        let ambient = AmbientLight::new(&self.context, 0.45, Srgba::WHITE);
        let sun =
            DirectionalLight::new(&self.context, 2.2, Srgba::WHITE, Vec3::new(-0.4, 0.3, -1.0));
        let lights: [&dyn three_d::Light; 2] = [&ambient, &sun];
        let target = RenderTarget::screen(&self.context, self.width, self.height);
        target.clear(ClearState::color_and_depth(0.97, 0.97, 0.98, 1.0, 1.0));
        for solids in [&self.points, &self.lines, &self.votes].into_iter().flatten() {
            target.render(&self.camera, solids, &lights);
        }
        for solid in &self.path {
            target.render(&self.camera, solid, &lights);
        }
        for solid in self.predicted.iter().chain(&self.truth).chain(&self.arrow) {
            target.render(&self.camera, solid, &lights);
        }
    }
}
