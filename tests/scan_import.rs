//! The scan importer on real RLBench data from `../shared/rlbench` (read into memory, never written into
//! the project): a zipped episode imports to the same episode as the folder; one real camera view given
//! as an RGB-D scan (PNGs + camera JSON) gives the same world points as the episode importer; and a real
//! cloud written as PLY and PCD, moved out of the workspace, comes back with the fit. A real
//! photograph as JPEG (scikit-image's `rocket`, fetched from PyPI) is a scan's colour.

use serde_json::json;
use sgrv2::data::rlbench::import_episode_dir;
use sgrv2::data::{
    Episode, FileMap, FitMode, Observation, PointCloud, Scan, fit_into_bounds, import_scan,
    zip_file_map,
};
use sgrv2::geometry::SceneBounds;
use sgrv2_tests::{fetched_asset, rlbench_episode};

const EPISODE_PATH: &str = "reach_target/variation0/episodes/episode0";

/// The real episode 0's files, under `prefix` (empty for none).
fn episode_files(prefix: &str) -> FileMap {
    let on_disk = FileMap::from_dir(&rlbench_episode(0)).unwrap();
    let mut files = FileMap::new("bundle");
    for path in on_disk.paths() {
        let inside = if prefix.is_empty() { path.to_string() } else { format!("{prefix}/{path}") };
        files.insert(&inside, on_disk.get(path).unwrap().to_vec());
    }
    files
}

fn dropped(name: &str, bytes: Vec<u8>) -> FileMap {
    let mut files = FileMap::new("drop");
    files.insert(name, bytes);
    files
}

/// The frames with labels that do not depend on where the episode was read from.
fn frames_without_labels(episode: &Episode) -> Vec<Observation> {
    episode.frames.iter().map(|f| Observation { label: String::new(), ..f.clone() }).collect()
}

fn the_episode(scan: Scan) -> Episode {
    let Scan::Episodes(mut episodes) = scan else { panic!("expected episodes, got {scan:?}") };
    assert_eq!(episodes.len(), 1);
    episodes.remove(0)
}

#[test]
fn a_zipped_episode_is_the_same_episode_as_its_folder() {
    let folder = import_episode_dir(&rlbench_episode(0)).unwrap();
    let zip = zip_file_map(&episode_files(EPISODE_PATH)).unwrap();
    let scan = import_scan(&dropped("demo.zip", zip)).unwrap();
    assert_eq!(scan.summary(), "1 RLBench episode (reach_target), 70 frames");
    assert!(scan.cloud().is_none());
    let zipped = the_episode(scan);
    assert_eq!(zipped.name, format!("drop/demo.zip/{EPISODE_PATH}"));
    assert_eq!(zipped.frames[3].label, format!("drop/demo.zip/{EPISODE_PATH} frame 3"));
    assert_eq!((zipped.task.as_deref(), zipped.variation), (Some("reach_target"), Some(0)));
    assert_eq!((&zipped.task, zipped.variation), (&folder.task, folder.variation));
    assert_eq!(zipped.warnings.len(), folder.warnings.len());
    assert_eq!(frames_without_labels(&zipped), frames_without_labels(&folder));

    // Zipped from inside the episode folder: the same frames, though the path no longer names the task.
    let zip = zip_file_map(&episode_files("")).unwrap();
    let flat = the_episode(import_scan(&dropped("episode0.zip", zip)).unwrap());
    assert_eq!(flat.task, None);
    assert_eq!(frames_without_labels(&flat), frames_without_labels(&folder));
}

/// The real front camera of frame `t` as a scan: its two PNGs and a camera JSON in sgrv2's layout.
fn front_scan(episode: &Episode, t: usize) -> FileMap {
    let on_disk = FileMap::from_dir(&rlbench_episode(0)).unwrap();
    let view = &episode.frames[t].cameras[0];
    assert_eq!(view.name, "front");
    let camera = json!({
        "width": view.camera.width,
        "height": view.camera.height,
        "intrinsics": view.camera.intrinsics.to_matrix(),
        "extrinsics": view.camera.extrinsics,
        "depth_encoding": "rlbench",
        "near": view.near,
        "far": view.far,
    });
    let mut files = FileMap::new("drop");
    files.insert("front.png", on_disk.get(&format!("front_rgb/{t}.png")).unwrap().to_vec());
    files.insert("front_depth.png", on_disk.get(&format!("front_depth/{t}.png")).unwrap().to_vec());
    files.insert("front.json", serde_json::to_vec(&camera).unwrap());
    files
}

#[test]
fn a_real_view_as_an_rgbd_scan_gives_the_importers_points() {
    let episode = import_episode_dir(&rlbench_episode(0)).unwrap();
    let scan = import_scan(&front_scan(&episode, 5)).unwrap();
    assert_eq!(scan.summary(), "RGB-D scan drop/front.png, 128 x 128, 16,384 points with depth");
    let Scan::Observation(obs) = &scan else { panic!("{scan:?}") };
    assert_eq!(obs.cameras[0].depth, episode.frames[5].cameras[0].depth);
    assert_eq!(obs.cameras[0].rgb, episode.frames[5].cameras[0].rgb);
    let everywhere = SceneBounds { min: [-100.0; 3], max: [100.0; 3] };
    let expected = episode.frames[5].camera_points(&[0], &everywhere);
    assert_eq!(scan.cloud().unwrap(), expected);
    // Cropped, it is the front camera's share of the policy's input.
    let cropped = obs.point_cloud(&SceneBounds::RLBENCH).unwrap();
    assert_eq!(cropped, episode.frames[5].camera_points(&[0], &SceneBounds::RLBENCH));
}

/// `cloud` as a binary little-endian PLY of float `x y z` and uchar colours.
fn to_ply(cloud: &PointCloud) -> Vec<u8> {
    let mut out = format!(
        "ply\nformat binary_little_endian 1.0\ncomment from the sgrv2 tests\nelement vertex {}\n\
         property float x\nproperty float y\nproperty float z\nproperty uchar red\n\
         property uchar green\nproperty uchar blue\nend_header\n",
        cloud.len()
    )
    .into_bytes();
    for (p, c) in cloud.xyz.iter().zip(&cloud.rgb) {
        p.iter().for_each(|v| out.extend(v.to_le_bytes()));
        out.extend(c);
    }
    out
}

/// `cloud` as an ascii PCD with PCL's packed float `rgb`.
fn to_pcd(cloud: &PointCloud) -> Vec<u8> {
    let mut out = format!(
        "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z rgb\nSIZE 4 4 4 4\n\
         TYPE F F F F\nCOUNT 1 1 1 1\nWIDTH {n}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {n}\n\
         DATA ascii\n",
        n = cloud.len()
    );
    for (p, c) in cloud.xyz.iter().zip(&cloud.rgb) {
        let packed = f32::from_bits(u32::from(c[0]) << 16 | u32::from(c[1]) << 8 | u32::from(c[2]));
        out += &format!("{} {} {} {packed:e}\n", p[0], p[1], p[2]);
    }
    out.into_bytes()
}

#[test]
fn a_real_cloud_as_ply_and_pcd_far_from_the_workspace_is_fitted_back() {
    let episode = import_episode_dir(&rlbench_episode(0)).unwrap();
    let bounds = SceneBounds::RLBENCH;
    let real = episode.frames[0].point_cloud(&bounds).unwrap();
    for mode in [FitMode::Level, FitMode::Move] {
        assert_eq!(
            fit_into_bounds(&real.xyz, &bounds, mode),
            None,
            "the real cloud is in the workspace"
        );
    }
    // A scan in its own frame: 10 m away along x.
    let mut away = real.clone();
    away.xyz.iter_mut().for_each(|p| p[0] += 10.0);
    for (name, bytes) in [("scan.ply", to_ply(&away)), ("scan.pcd", to_pcd(&away))] {
        let scan = import_scan(&dropped(name, bytes)).unwrap();
        assert_eq!(
            scan.summary(),
            format!(
                "{} cloud drop/{name}, {} points",
                &name[5..].to_uppercase(),
                grouped(real.len())
            )
        );
        let mut cloud = scan.cloud().unwrap();
        assert_eq!((&cloud.xyz, &cloud.rgb), (&away.xyz, &away.rgb), "{name}");
        let moved = fit_into_bounds(&cloud.xyz, &bounds, FitMode::Move).unwrap();
        assert!((moved.transform.position[0] + 10.0).abs() < 0.6, "{name}: {moved}");
        // Levelled, the real table is found level already (turned under a degree) and stays at
        // RLBench's table height.
        let fit = fit_into_bounds(&cloud.xyz, &bounds, FitMode::Level).unwrap();
        let levelled = fit.levelled.unwrap_or_else(|| panic!("{name}: no table found: {fit}"));
        assert!(levelled.degrees < 1.0 && levelled.inliers * 5 > cloud.len(), "{name}: {fit}");
        let offset = fit.transform.position;
        assert!((offset[0] + 10.0).abs() < 0.6 && offset[2].abs() < 0.01, "{name}: {fit}");
        fit.apply(&mut cloud.xyz);
        let inside = cloud.xyz.iter().filter(|p| bounds.contains(p.map(f64::from))).count();
        assert!(
            inside * 2 > cloud.len(),
            "{name}: {inside} of {} inside after the fit",
            cloud.len()
        );
        // A position predicted in the workspace maps back to the scan's frame.
        let predicted = bounds.centre();
        assert!((fit.undo_position(predicted)[0] - predicted[0] - 10.0).abs() < 0.6);
    }
}

fn grouped(n: usize) -> String {
    let s = n.to_string();
    let mut out = String::new();
    for (i, d) in s.chars().enumerate() {
        if i > 0 && (s.len() - i).is_multiple_of(3) {
            out.push(',');
        }
        out.push(d);
    }
    out
}

#[test]
fn a_real_photograph_as_jpeg_colours_an_rgbd_scan_as_libjpeg_decodes_it() {
    let (width, height) = (640u32, 427u32);
    let mut depth = Vec::new();
    let mut encoder = png::Encoder::new(&mut depth, width, height);
    encoder.set_color(png::ColorType::Grayscale);
    encoder.set_depth(png::BitDepth::Sixteen);
    let metre = 1000u16.to_be_bytes(); // 16-bit millimetres: a wall 1 m away
    let pixels = metre.repeat((width * height) as usize);
    encoder.write_header().unwrap().write_image_data(&pixels).unwrap();
    let camera = json!({
        "width": width,
        "height": height,
        "intrinsics": [[500.0, 0.0, 320.0], [0.0, 500.0, 213.5], [0.0, 0.0, 1.0]],
    });
    let mut files = FileMap::new("drop");
    files.insert("rocket.jpg", fetched_asset("rocket.jpg"));
    files.insert("depth.png", depth);
    files.insert("camera.json", serde_json::to_vec(&camera).unwrap());

    let scan = import_scan(&files).unwrap();
    assert_eq!(scan.summary(), "RGB-D scan drop/rocket.jpg, 640 x 427, 273,280 points with depth");
    let Scan::Observation(obs) = &scan else { panic!("{scan:?}") };
    let image = &obs.cameras[0].rgb;
    // Pillow 13 (libjpeg-turbo) on the same file: the mean colour, and five pixels (x, y). JPEG
    // decoders may differ by a level or two in the IDCT and the chroma upsampling.
    let n = (width * height) as f64;
    let mean: Vec<f64> = (0..3)
        .map(|c| image.data.iter().skip(c).step_by(3).map(|&v| f64::from(v)).sum::<f64>() / n)
        .collect();
    for (ours, theirs) in mean.iter().zip([52.266, 61.294, 82.271]) {
        assert!((ours - theirs).abs() < 0.5, "mean colour {mean:?}");
    }
    let pillow = [
        ((0, 0), [17, 33, 58]),
        ((320, 213), [132, 123, 114]),
        ((100, 400), [77, 75, 76]),
        ((639, 426), [83, 61, 37]),
        ((500, 50), [20, 34, 60]),
    ];
    for ((x, y), theirs) in pillow {
        let i = 3 * (y * width as usize + x);
        let ours = &image.data[i..i + 3];
        let off = ours.iter().zip(theirs).map(|(&a, b): (&u8, u8)| a.abs_diff(b)).max().unwrap();
        assert!(off <= 3, "pixel ({x}, {y}): ours {ours:?}, Pillow's {theirs:?}");
    }
    // Every pixel has depth, so the cloud carries the photograph's colours one for one.
    let cloud = scan.cloud().unwrap();
    assert_eq!(cloud.len(), 273_280);
    let centre = cloud.pixel.iter().position(|&(_, p)| p == 213 * width + 320).unwrap();
    assert_eq!(cloud.rgb[centre].to_vec(), image.data[3 * (213 * 640 + 320)..][..3].to_vec());
}
