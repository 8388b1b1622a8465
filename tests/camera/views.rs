//! Projection, the pinhole, depth of field against the circle-of-confusion formulas, keyframes and eye
//! mode.

use super::*;

#[test]
fn a_known_point_projects_to_the_expected_pixel() {
    // vfov 30°, 128², point at (x, y, −z): pixel = ((x/(z tan 15°) + 1)·64, (1 − y/(z tan 15°))·64).
    let p = Vec3::new(0.3, -0.2, -3.0);
    let (image, view) = render(emitter_scene(
        p,
        0.05,
        camera(128, 0.0, 1, LensModel::ThinLens),
    ));
    let t = 15f32.to_radians().tan();
    let expected = (
        (0.3 / (3.0 * t) + 1.0) * 64.0,
        (1.0 + 0.2 / (3.0 * t)) * 64.0,
    );
    let (cx, cy, _) = moments(&image);
    assert!(
        (cx - expected.0).abs() < 0.75 && (cy - expected.1).abs() < 0.75,
        "lit at ({cx}, {cy}), expected {expected:?}"
    );
    let projected = view.project(p).unwrap();
    assert!((projected.0 - expected.0).abs() < 1e-3 && (projected.1 - expected.1).abs() < 1e-3);
}

#[test]
fn a_zero_aperture_is_the_pinhole_image() {
    let scene = eyeglare::camera::scene::demo::demo();
    let mut pinhole = scene.camera.clone();
    pinhole.width = 96;
    pinhole.height = 54;
    pinhole.lens_samples = 4;
    pinhole.aperture_mm = 0.0;
    let mut thin = pinhole.clone();
    thin.focus_distance_m = 3.0; // irrelevant without an aperture
    let mut lecture = thin.clone();
    lecture.lens_model = LensModel::Lecture;
    let renderer = Renderer::new(scene);
    let mut a = HdrImage::new(1, 1);
    let mut b = HdrImage::new(1, 1);
    let mut c = HdrImage::new(1, 1);
    renderer.render(&CameraView::at(&pinhole, 0.0, None, None), 3, 0, &mut a);
    renderer.render(&CameraView::at(&thin, 0.0, None, None), 3, 0, &mut b);
    renderer.render(&CameraView::at(&lecture, 0.0, None, None), 3, 0, &mut c);
    assert!(a == b && b == c);
}

#[test]
fn depth_of_field_follows_the_circle_of_confusion() {
    for model in [LensModel::ThinLens, LensModel::Lecture] {
        for z in [1.0f32, 4.0, 8.0] {
            let side = 0.02 * z; // the same few pixels at every depth
            let (image, view) = render(emitter_scene(
                Vec3::new(0.0, 0.0, -z),
                side,
                camera(160, 200.0, 256, model),
            ));
            let (_, _, m2) = moments(&image);
            // Square emitter of side a px: E[r²] = a²/6; a uniform blur disc of diameter C: C²/8; they add.
            let a_px = side / (2.0 * z * view.tan_half) * 160.0;
            let measured = (8.0 * (m2 - a_px * a_px / 6.0 - 1.0 / 6.0)).max(0.0).sqrt();
            let expected = view.blur_px(z);
            let err = (measured - expected).abs() / expected;
            println!(
                "{model:?} z = {z} m: measured {measured:.2} px, formula {expected:.2} px ({:+.2} %)",
                100.0 * (measured / expected - 1.0)
            );
            assert!(
                err < 0.05,
                "{model:?}, z = {z} m: blur {measured:.2} px, formula {expected:.2} px ({:.1} %)",
                100.0 * err
            );
        }
    }
    // Sanity of the thin-lens formula itself: δ = |z_d/z − 1| fℓ/(z_d − f) on the image plane at d.
    let view = CameraView::at(&camera(160, 200.0, 2, LensModel::ThinLens), 0.0, None, None);
    let (f, l, zd, z) = (view.focal_length_m(), view.aperture_m, view.focus_m, 4.0f32);
    let delta = (zd / z - 1.0).abs() * f * l / (zd - f);
    let d_image = f * zd / (zd - f);
    let px = delta / (2.0 * d_image * view.tan_half) * 160.0;
    assert!(
        (px - view.blur_px(z)).abs() < 1e-3 * px,
        "{px} vs {}",
        view.blur_px(z)
    );
}

#[test]
fn eye_mode_closes_the_loop_scene_to_pupil() {
    use eyeglare::camera::render::RenderTarget;
    let mut scene = eyeglare::camera::scene::demo::demo();
    scene.camera.eye_mode = true;
    scene.camera.width = 64;
    scene.camera.height = 36;
    scene.camera.lens_samples = 4;
    let config = eyeglare::Config::default();
    let mut sim = eyeglare::Simulation::new(&config);
    sim.world
        .remove_resource::<eyeglare::eye::resources::LuminanceSchedule>();
    sim.world
        .insert_resource(RenderTarget::new(Renderer::new(scene), 1));
    sim.world
        .insert_resource(eyeglare::glare::composite::SourceFrame {
            image: HdrImage::new(1, 1),
            margin: 0,
        });
    for _ in 0..3 {
        sim.step();
        let pupil = sim
            .world
            .query::<&eyeglare::eye::components::Pupil>()
            .single(&sim.world)
            .unwrap()
            .diameter_mm;
        let target = sim.world.resource::<RenderTarget>();
        let view = target.view.unwrap();
        // The camera's aperture is the pupil; d is the pupil–retina distance.
        assert!((f64::from(view.aperture_m) * 1e3 - pupil).abs() < 1e-4);
        assert!((view.constant_m - 0.022).abs() < 1e-6);
        let input = sim
            .world
            .resource::<eyeglare::eye::resources::AdaptationInput>()
            .luminance_cd_m2;
        assert!(
            input > 0.0 && input < 1e6,
            "the probe set the adaptation input: {input}"
        );
    }
    // The pupil adapts toward the scene's luminance (the night street is darker than the 1 cd/m² start).
    let first = sim.state().pupil_mean_mm;
    sim.fast_forward_to(60);
    assert!(sim.state().pupil_mean_mm != first);
}

#[test]
fn keyframes_move_the_camera_linearly() {
    use eyeglare::camera::scene::Keyframe;
    let mut cam = camera(64, 0.0, 1, LensModel::ThinLens);
    cam.keyframes = vec![
        Keyframe {
            time_s: 1.0,
            eye: [0.0, 0.0, 0.0],
            look_at: [0.0, 0.0, -1.0],
        },
        Keyframe {
            time_s: 3.0,
            eye: [2.0, 0.0, 0.0],
            look_at: [2.0, 0.0, -1.0],
        },
    ];
    let at = |t: f64| CameraView::at(&cam, t, None, None).eye;
    assert_eq!(at(0.0), Vec3::ZERO, "clamped before the first key");
    assert!(
        (at(2.0) - Vec3::new(1.0, 0.0, 0.0)).length() < 1e-6,
        "halfway: {:?}",
        at(2.0)
    );
    assert_eq!(
        at(9.0),
        Vec3::new(2.0, 0.0, 0.0),
        "clamped after the last key"
    );
}
