//! Config, metrics, confusion matrix and PNG output.

use quadmesh_train::config::OptimConfig;
use quadmesh_train::plot::{Image, Series, crc32, line_plot};
use quadmesh_train::{Confusion, InputFeatures, Readout, Task, TrainArgs, TrainConfig, TrainError};

#[test]
fn defaults_are_the_papers_and_the_config_files_match_the_presets() {
    let c = TrainConfig::default();
    assert_eq!(c.optim.lr, 1e-3);
    assert_eq!(c.optim.batch_size, 8);
    assert_eq!(
        (c.optim.niter, c.optim.niter_decay, c.epochs),
        (350, 700, 1050)
    );
    assert_eq!(c.augment.num_aug, 30);
    assert_eq!(c.model.net.channels, [64, 128, 256, 256]);
    assert_eq!(c.model.net.pool_targets, [1100, 900, 600, 400]);
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs");
    let paper = TrainConfig::load(&root.join("paper.toml")).expect("paper.toml");
    let mut want = TrainConfig::default();
    want.run.out = "runs/paper".into();
    assert_eq!(paper, want);
    let quick = TrainConfig::load(&root.join("quick.toml")).expect("quick.toml");
    assert_eq!(quick, TrainConfig::quick());
    // The psb-quad accuracy config (docs/RESULTS.md): the quick network on the shared data,
    // a head reading every level, the surface and ball channels, canonical re-tessellation
    // (quadric-error simplification),
    // 250 epochs, with re-tessellation and anisotropic scaling N(1, 0.075) of each variant as
    // the augmentations, scored also with 32 test-time re-tessellations.
    let psb = TrainConfig::load(&root.join("psb-quad.toml")).expect("psb-quad.toml");
    let mut want = TrainConfig::quick();
    want.data.root = "../shared/datasets/psb-quad".into();
    want.augment.num_aug = 12;
    (want.augment.scale, want.augment.slide, want.augment.rotate) = (true, false, false);
    want.augment.scale_sigma = 0.075;
    want.augment.retess = true;
    (want.augment.retess_prob, want.augment.retess_min) = (0.75, 0.8);
    want.augment.retess_max = 1.2;
    want.epochs = 250;
    (want.optim.niter, want.optim.niter_decay) = (125, 125);
    want.optim.label_smoothing = 0.2;
    want.run.out = "runs/psb-quad".into();
    want.model.net.readout = Readout::Levels;
    want.model.features = InputFeatures::SurfaceBall;
    // Every mesh re-tessellated to 1,800 edges through a Catmull-Clark step first, split 1->4
    // again while it has fewer than 8 x 1,800 edges, simplified with the quadric error in the
    // priority.
    (want.model.canonical_edges, want.model.canonical_smooth) = (1800, true);
    want.model.canonical_quadric = 3.0;
    want.model.canonical_refine = 8.0;
    want.run.final_tta = 32;
    want.run.progress = false;
    assert_eq!(psb, want);
    // The whole config survives a TOML round trip.
    let text = quick.to_toml();
    assert_eq!(
        TrainConfig::from_toml(&text, "x".as_ref()).expect("round trip"),
        quick
    );
}

#[test]
fn config_errors_name_the_key() {
    let err = TrainConfig::from_toml("[optim]\nlr = 1e-3\nlearning_rate = 2\n", "c.toml".as_ref())
        .expect_err("unknown key");
    let text = err.to_string();
    assert!(
        text.contains("c.toml") && text.contains("learning_rate"),
        "{text}"
    );
    let err = TrainConfig::from_toml("[optim]\nbatch_size = 0\n", "c.toml".as_ref())
        .expect_err("zero batch");
    assert!(matches!(
        err,
        TrainError::InvalidConfig {
            field: "optim.batch_size",
            ..
        }
    ));
    let mut c = TrainConfig::default();
    c.set("optim.lr", "1e-4").expect("set");
    c.set("model.channels", "[16, 32, 32, 32]").expect("set");
    c.set("task", "segmentation").expect("set");
    c.set("data.root", "elsewhere").expect("set");
    assert_eq!(c.optim.lr, 1e-4);
    assert_eq!(c.model.net.channels, [16, 32, 32, 32]);
    assert_eq!(c.task, Task::Segmentation);
    assert_eq!(c.data.root, std::path::PathBuf::from("elsewhere"));
    assert!(matches!(
        c.set("optim.lr_typo", "1"),
        Err(TrainError::UnknownKey { .. })
    ));
    assert!(matches!(
        c.set("optim", "1"),
        Err(TrainError::UnknownKey { .. })
    ));
    assert!(matches!(
        c.set("optim.lr", "fast"),
        Err(TrainError::ConfigParse { .. })
    ));
}

#[test]
fn lambda_schedule_matches_equation_12() {
    let o = OptimConfig::default();
    assert_eq!(o.lr_at(0), 1e-3);
    assert_eq!(o.lr_at(349), 1e-3);
    assert!((o.lr_at(350) - 1e-3 * (1.0 - 1.0 / 701.0)).abs() < 1e-15);
    assert!((o.lr_at(1049) - 1e-3 * (1.0 - 700.0 / 701.0)).abs() < 1e-15);
    assert_eq!(o.lr_at(5000), 0.0);
}

/// The arguments resolve in order: the config (the quick preset without one), then the
/// flags, then the overrides; a resumed run's base is its own `config.toml`.
#[test]
fn train_arguments_resolve() {
    assert_eq!(
        TrainArgs::default().resolve().expect("quick"),
        TrainConfig::quick()
    );
    let a = TrainArgs {
        data: Some("d".into()),
        task: Some(Task::Segmentation),
        epochs: Some(3),
        out: Some("o".into()),
        overrides: vec![
            ("optim.lr".into(), "1e-4".into()),
            ("seed".into(), "3".into()),
        ],
        ..TrainArgs::default()
    };
    let c = a.resolve().expect("resolve");
    assert_eq!(c.data.root, std::path::PathBuf::from("d"));
    assert_eq!(
        (c.task, c.epochs, c.optim.lr, c.seed),
        (Task::Segmentation, 3, 1e-4, 3)
    );
    assert_eq!(c.run.out, std::path::PathBuf::from("o"));
    let dir = std::env::temp_dir().join(format!("quadmesh-train-{}-resolve", std::process::id()));
    std::fs::create_dir_all(&dir).expect("mkdir");
    let mut saved = TrainConfig::quick();
    saved.seed = 9;
    saved.run.out = dir.clone();
    std::fs::write(dir.join("config.toml"), saved.to_toml()).expect("write");
    let resume = TrainArgs {
        out: Some(dir.clone()),
        epochs: Some(7),
        resume: true,
        ..TrainArgs::default()
    };
    let c = resume.resolve().expect("resume resolves");
    assert_eq!((c.seed, c.epochs), (9, 7));
    assert_eq!(c.resume_conflict(&saved), None);
    let mut other = c.clone();
    other.optim.lr *= 2.0;
    assert_eq!(other.resume_conflict(&saved), Some("optim"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn confusion_matrix_counts_and_prints() {
    let mut c = Confusion::new(vec!["cow".into(), "lion".into()]);
    for (t, p) in [(0, 0), (0, 0), (0, 0), (0, 1), (1, 1), (1, 1)] {
        c.add(t, p);
    }
    assert_eq!(c.total(), 6);
    assert!((c.accuracy() - 5.0 / 6.0).abs() < 1e-12);
    assert_eq!(c.rates()[0], [0.75, 0.25]);
    let csv = c.to_csv();
    assert!(
        csv.starts_with("true\\predicted,cow,lion\ncow,75.0,25.0\nlion,0.0,100.0\n"),
        "{csv}"
    );
    let table = c.to_table();
    assert!(
        table.contains("75%") && table.contains("accuracy 83.33%"),
        "{table}"
    );
}

/// Walks the PNG chunks, checking every CRC; returns (width, height, chunk names).
fn parse_png(bytes: &[u8]) -> (u32, u32, Vec<String>) {
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    let mut i = 8;
    let mut names = Vec::new();
    let (mut w, mut h) = (0, 0);
    while i < bytes.len() {
        let len = u32::from_be_bytes(bytes[i..i + 4].try_into().expect("len")) as usize;
        let kind = &bytes[i + 4..i + 8];
        let data = &bytes[i + 8..i + 8 + len];
        let crc = u32::from_be_bytes(bytes[i + 8 + len..i + 12 + len].try_into().expect("crc"));
        assert_eq!(crc, crc32(&[kind, data]));
        if kind == b"IHDR" {
            w = u32::from_be_bytes(data[..4].try_into().expect("w"));
            h = u32::from_be_bytes(data[4..8].try_into().expect("h"));
        }
        names.push(String::from_utf8_lossy(kind).into_owned());
        i += 12 + len;
    }
    (w, h, names)
}

#[test]
fn png_encoder_writes_valid_chunks() {
    assert_eq!(crc32(&[b"IEND"]), 0xAE42_6082);
    assert_eq!(crc32(&[b"123456789"]), 0xCBF4_3926);
    let img = line_plot(
        &[Series {
            points: &[(1.0, 2.0), (2.0, 1.0), (3.0, 0.5)],
            color: [255, 0, 0],
        }],
        120,
        80,
        None,
    );
    assert!(img.rgb.chunks(3).any(|p| p == [255, 0, 0]));
    let (w, h, names) = parse_png(&img.to_png());
    assert_eq!((w, h), (120, 80));
    assert_eq!(names, ["IHDR", "IDAT", "IEND"]);
    // The image data decompresses to height rows of 1 + 3 width bytes.
    let png = Image::new(3, 2, [1, 2, 3]).to_png();
    let idat_len = u32::from_be_bytes(png[33..37].try_into().expect("len")) as usize;
    let mut raw = Vec::new();
    use std::io::Read;
    flate2::read::ZlibDecoder::new(&png[41..41 + idat_len])
        .read_to_end(&mut raw)
        .expect("zlib");
    assert_eq!(
        raw,
        [0, 1, 2, 3, 1, 2, 3, 1, 2, 3, 0, 1, 2, 3, 1, 2, 3, 1, 2, 3]
    );
}
