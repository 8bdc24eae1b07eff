//! `ankle view` (the 3-D viewer page, optional PNG frames), `ankle model build` and
//! `ankle model pick`.

use std::path::{Path, PathBuf};
use std::process::Command;

use ankle_cli::view::{frames_from_table, pick_html, view_html, Frames, MeshSet, PickOptions};
use ankle_core::build::{build_model, check_on_meshes, AxesSpec, LandmarkFile, MeshPlacement};
use ankle_core::mesh::Mesh;
use ankle_core::spec::{Frame, Side};
use ankle_core::{AnkleError, Model};

use crate::ModelArgs;

#[derive(clap::Args, Debug)]
pub struct ViewArgs {
    /// A result of `ankle simulate` (CSV or .sto); the model's neutral pose when omitted.
    pub result: Option<PathBuf>,
    #[command(flatten)]
    pub model: ModelArgs,
    /// Where to write the page (one self-contained HTML file).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Folder of bone meshes (.vtp, .stl, .obj) named in the --landmarks file's `meshes` table;
    /// the gait2392 meshes when omitted.
    #[arg(long, requires = "landmarks")]
    pub meshes: Option<PathBuf>,
    /// Landmarks file: the meshes' bodies and the scan's axes (see `ankle model build`).
    #[arg(long)]
    pub landmarks: Option<PathBuf>,
    /// Show every k-th row of the result.
    #[arg(long, value_name = "K", default_value_t = 1)]
    pub every: usize,
    /// Also write PNG frames into this folder (headless Chromium; no display needed).
    #[arg(long, value_name = "DIR")]
    pub png: Option<PathBuf>,
    /// Number of PNG frames, evenly spaced over the result.
    #[arg(long, value_name = "N", default_value_t = 5)]
    pub png_frames: usize,
    /// PNG size in pixels, WIDTHxHEIGHT.
    #[arg(long, value_name = "WxH", default_value = "1024x768")]
    pub png_size: String,
}

fn io(path: &Path, message: impl Into<String>) -> AnkleError {
    AnkleError::Io {
        path: path.display().to_string(),
        message: message.into(),
    }
}

fn refuse_overwrite(output: &Path, inputs: &[Option<&Path>]) -> Result<(), AnkleError> {
    let out = crate::paths::resolved(output);
    if inputs
        .iter()
        .flatten()
        .any(|i| crate::paths::resolved(i) == out)
    {
        return Err(io(output, "would overwrite an input of this command"));
    }
    Ok(())
}

fn read_landmarks(path: &Path) -> Result<LandmarkFile, AnkleError> {
    let text = ankle_core::text::read_text(path, crate::max_input_bytes())?;
    LandmarkFile::from_json(&text).map_err(|e| match e {
        AnkleError::Input { field, message } => {
            AnkleError::input(field, format!("{message} (in {})", path.display()))
        }
        other => other,
    })
}

fn mesh_set(meshes: Option<&Path>, landmarks: Option<&Path>) -> Result<MeshSet, AnkleError> {
    match (meshes, landmarks) {
        (Some(dir), Some(lm)) => {
            MeshSet::from_dir(dir, read_landmarks(lm)?, crate::max_input_bytes())
        }
        _ => MeshSet::default_set(),
    }
}

pub fn view(args: &ViewArgs) -> Result<(), AnkleError> {
    let model = args.model.load()?;
    refuse_overwrite(
        &args.output,
        &[
            args.result.as_deref(),
            args.model.model.as_deref(),
            args.landmarks.as_deref(),
        ],
    )?;
    let frames = match &args.result {
        Some(r) => {
            let table = crate::tables::read_table(r).map_err(|m| io(r, m))?;
            frames_from_table(&model, &table, args.every).map_err(|m| io(r, m))?
        }
        None => Frames::neutral(),
    };
    let meshes = mesh_set(args.meshes.as_deref(), args.landmarks.as_deref())?;
    let title = match &args.result {
        Some(r) => format!("{}: {}", model.spec.name, r.display()),
        None => format!("{} (neutral pose)", model.spec.name),
    };
    let html = view_html(&model, &frames, &meshes, &title)?;
    write(&args.output, &html)?;
    println!(
        "wrote {} ({} frames, {} elements, {:.1} MB)",
        args.output.display(),
        frames.times.len(),
        model.n_ligaments() + model.n_muscles(),
        html.len() as f64 / 1048576.0
    );
    if let Some(dir) = &args.png {
        let shots = png_frames(
            &args.output,
            dir,
            frames.times.len(),
            args.png_frames,
            &args.png_size,
        )?;
        println!("wrote {shots} PNG frames into {}", dir.display());
    }
    Ok(())
}

fn write(output: &Path, text: &str) -> Result<(), AnkleError> {
    crate::output::write_atomic(output, text).map_err(|e| io(output, e))
}

/// The Chromium to drive: `$ANKLE_CHROMIUM`, else the first of the usual names on PATH.
pub fn find_chromium() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("ANKLE_CHROMIUM") {
        return Some(PathBuf::from(p));
    }
    let path = std::env::var_os("PATH")?;
    [
        "chromium",
        "chromium-browser",
        "google-chrome",
        "google-chrome-stable",
    ]
    .iter()
    .flat_map(|n| std::env::split_paths(&path).map(move |d| d.join(n)))
    .find(|p| p.is_file())
}

fn parse_size(s: &str) -> Option<(u32, u32)> {
    let (w, h) = s.split_once('x')?;
    let (w, h) = (w.parse().ok()?, h.parse().ok()?);
    ((16..=8192).contains(&w) && (16..=8192).contains(&h)).then_some((w, h))
}

/// Screenshots of `count` frames of the page, each by one headless Chromium run.
fn png_frames(
    page: &Path,
    dir: &Path,
    n_frames: usize,
    count: usize,
    size: &str,
) -> Result<usize, AnkleError> {
    let (w, h) = parse_size(size).ok_or_else(|| {
        AnkleError::input(
            "--png-size",
            format!("{size:?}: expected WIDTHxHEIGHT, 16 to 8192 each"),
        )
    })?;
    if count == 0 || count > 10_000 {
        return Err(AnkleError::input("--png-frames", "expected 1 to 10000"));
    }
    let chromium = find_chromium().ok_or_else(|| {
        AnkleError::input(
            "--png",
            "no Chromium found (install chromium, or set ANKLE_CHROMIUM to its path)",
        )
    })?;
    std::fs::create_dir_all(dir).map_err(|e| io(dir, e.to_string()))?;
    let url = format!("file://{}", crate::paths::resolved(page).display());
    let profile = tempfile::tempdir().map_err(|e| io(dir, e.to_string()))?;
    let count = count.min(n_frames);
    for i in 0..count {
        let k = if count > 1 {
            i * (n_frames - 1) / (count - 1)
        } else {
            0
        };
        let png = dir.join(format!("frame_{k:05}.png"));
        let status = Command::new(&chromium)
            .args(chromium_args(profile.path(), w, h))
            .arg(format!("--screenshot={}", png.display()))
            .arg(format!("{url}#frame={k}"))
            .output()
            .map_err(|e| io(&chromium, e.to_string()))?;
        if !png.is_file() {
            return Err(io(
                &png,
                format!(
                    "Chromium wrote no screenshot ({}): {}",
                    status.status,
                    String::from_utf8_lossy(&status.stderr)
                        .lines()
                        .last()
                        .unwrap_or("")
                ),
            ));
        }
    }
    Ok(count)
}

/// Headless Chromium with software WebGL (SwiftShader): no display, no GPU, no network.
pub fn chromium_args(profile: &Path, w: u32, h: u32) -> Vec<String> {
    vec![
        "--headless".into(),
        "--no-sandbox".into(),
        "--hide-scrollbars".into(),
        "--use-angle=swiftshader".into(),
        "--enable-unsafe-swiftshader".into(),
        "--ignore-gpu-blocklist".into(),
        "--no-first-run".into(),
        "--disable-extensions".into(),
        "--virtual-time-budget=3000".into(),
        format!("--user-data-dir={}", profile.display()),
        format!("--window-size={w},{h}"),
    ]
}

pub fn build(
    landmarks: &Path,
    elements: Option<&Path>,
    meshes: Option<&Path>,
    output: &Path,
) -> Result<(), AnkleError> {
    refuse_overwrite(output, &[Some(landmarks), elements])?;
    let lm = read_landmarks(landmarks)?;
    let text = match elements {
        Some(e) => ankle_core::text::read_text(e, crate::max_input_bytes())?,
        None => ankle_core::build::DEFAULT_ELEMENTS_JSON.to_string(),
    };
    if let Some(dir) = meshes {
        let mut list = Vec::new();
        for file in lm.meshes.keys() {
            list.push((
                file.clone(),
                Mesh::from_file(&dir.join(file), crate::max_input_bytes())?,
            ));
        }
        check_on_meshes(&lm, &list)?;
    }
    let spec = build_model(&lm, &text).map_err(|e| match elements {
        Some(p) => e.in_file(p),
        None => e,
    })?;
    let model = Model::from_spec(spec)?;
    write(output, &model.to_json())?;
    println!(
        "built {} from {} landmarks: {} ligaments, {} muscles -> {}",
        model.spec.name,
        lm.landmarks.len(),
        model.n_ligaments(),
        model.n_muscles(),
        output.display()
    );
    Ok(())
}

/// The body a mesh file is on, from its name (tibia, fibula → tibia; talus; else the foot).
fn frame_of(file: &str) -> Frame {
    let f = file.to_ascii_lowercase();
    if f.contains("tibia") || f.contains("fibula") {
        Frame::Tibia
    } else if f.contains("talus") {
        Frame::Talus
    } else {
        Frame::Foot
    }
}

/// A new landmarks file for the meshes in `dir` (scan axes from four landmarks).
fn fresh_landmarks(dir: &Path, left: bool, units: &str) -> Result<LandmarkFile, AnkleError> {
    let mut files: Vec<String> = std::fs::read_dir(dir)
        .map_err(|e| io(dir, e.to_string()))?
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| {
            let l = n.to_ascii_lowercase();
            l.ends_with(".vtp") || l.ends_with(".stl") || l.ends_with(".obj")
        })
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(io(dir, "no .vtp, .stl or .obj mesh in this folder"));
    }
    let meshes = files
        .into_iter()
        .map(|f| {
            let p = MeshPlacement {
                frame: frame_of(&f),
                rotation: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
                translation: [0.0; 3],
                source: Some("scan coordinates; body from the file name".into()),
            };
            (f, p)
        })
        .collect();
    Ok(LandmarkFile {
        format: ankle_core::build::LANDMARKS_FORMAT.into(),
        version: 1,
        description: None,
        side: if left { Side::Left } else { Side::Right },
        units: units.into(),
        axes: AxesSpec::Landmarks {
            origin: "ankle_centre".into(),
            superior: "knee_centre".into(),
            medial: "medial_malleolus".into(),
            lateral: "lateral_malleolus".into(),
        },
        meshes,
        landmarks: Default::default(),
    })
}

pub struct PickArgs<'a> {
    pub meshes: &'a Path,
    pub landmarks: Option<&'a Path>,
    pub elements: Option<&'a Path>,
    pub left: bool,
    pub units: &'a str,
    pub output: &'a Path,
}

pub fn pick(a: &PickArgs) -> Result<(), AnkleError> {
    refuse_overwrite(a.output, &[a.landmarks, a.elements])?;
    let lm = match a.landmarks {
        Some(p) => read_landmarks(p)?,
        None => fresh_landmarks(a.meshes, a.left, a.units)?,
    };
    let set = MeshSet::from_dir(a.meshes, lm, crate::max_input_bytes())?;
    let text = match a.elements {
        Some(e) => ankle_core::text::read_text(e, crate::max_input_bytes())?,
        None => ankle_core::build::DEFAULT_ELEMENTS_JSON.to_string(),
    };
    let title = format!("ankle model pick: {}", a.meshes.display());
    let html = pick_html(&set, &text, &PickOptions { title })?;
    write(a.output, &html)?;
    println!(
        "wrote {} ({} meshes): open it in a browser, place the landmarks, download landmarks.json",
        a.output.display(),
        set.meshes.len()
    );
    Ok(())
}
