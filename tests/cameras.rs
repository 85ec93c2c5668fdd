//! The shipped camera presets frame the bubble's tank as intended: in the `side` view the
//! still water line crosses the image at the row the camera model predicts, near the middle,
//! and the `oblique` view looks down on the water.

use glam::Vec3;
use mesher::Mesh;
use pipeline::config::Config;

#[test]
fn side_view_water_line_is_at_the_predicted_row() {
    let cfg = Config::load(std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/pipeline.toml"))).unwrap();
    let scene = &cfg.scenes["bubble"];
    let sim::Geometry::Bubble(b) = &scene.geometry else { panic!("bubble is not a bubble") };
    let (w, d) = (b.tank_width as f32, b.water_depth as f32);
    let cam = &scene.cameras["side"];
    let params = render::RenderParams { spp: 4, ..cfg.render.clone() };
    let stage = scene.stage_for_render();
    let env = params.environment().unwrap();
    let with = render::render_frame(&Mesh::cuboid(Vec3::ZERO, Vec3::new(w, w, d)), cam, &stage, &params, &env).unwrap();
    let without = render::render_frame(&Mesh::default(), cam, &stage, &params, &env).unwrap();
    let (iw, ih) = (params.width, params.height);
    let x = iw / 2;
    let first = (0..ih)
        .find(|&y| (with.pixels[(x + iw * y) as usize] - without.pixels[(x + iw * y) as usize]).abs().max_element() > 0.02)
        .expect("the water shows in the side view");
    // The camera sits just above the water line; the water's top, seen at a grazing angle,
    // mirrors the set above it, so the water first shows near the front face's top edge.
    // One millimetre at the tank is about 8 rows here: the line must be within it.
    let proj = render::Projection::new(cam, iw, ih);
    let (_, near) = proj.project(Vec3::new(w / 2.0, 0.0, d)).unwrap();
    let (_, mm_below) = proj.project(Vec3::new(w / 2.0, 0.0, d - 1e-3)).unwrap();
    assert!((first as f32 - near).abs() <= mm_below - near, "water line at row {first}, predicted {near} (1 mm = {} rows)", mm_below - near);
    assert!((first as f32) > 0.35 * ih as f32 && (first as f32) < 0.65 * ih as f32, "the water line is near the middle: row {first}");
    // The oblique camera looks down.
    let o = &scene.cameras["oblique"];
    assert!(o.position[2] > o.target[2] + 0.02);
}
