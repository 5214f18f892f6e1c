//! `World::load` on a directory of fuzzed files and a fuzzed list of scan ids (which become
//! file names): never a panic, scans sorted, and no scan id reaches a file outside the
//! directory (a valid `outside_connectivity.json` sits next to it as bait).
#![no_main]

use altr_core::World;
use arbitrary::Arbitrary;
use libfuzzer_sys::fuzz_target;
use std::path::PathBuf;
use std::sync::OnceLock;

#[derive(Arbitrary, Debug)]
struct Input {
    /// (scan id, file text) pairs written as `<id>_connectivity.json` when the id is a plain
    /// file name.
    files: Vec<(String, String)>,
    /// Scan ids asked for (`None`: every file of the directory).
    asked: Option<Vec<String>>,
}

const BAIT: &str = r#"[{"image_id": "v", "pose": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1], "included": true, "unobstructed": [false]}]"#;

/// `<tmp>/altr-fuzz-<pid>/` with the bait, and the `inner/` directory the files go to.
fn dirs() -> &'static (PathBuf, PathBuf) {
    static DIRS: OnceLock<(PathBuf, PathBuf)> = OnceLock::new();
    DIRS.get_or_init(|| {
        let root = std::env::temp_dir().join(format!("altr-fuzz-{}", std::process::id()));
        let inner = root.join("inner");
        std::fs::create_dir_all(&inner).unwrap();
        std::fs::write(root.join("outside_connectivity.json"), BAIT).unwrap();
        (root, inner)
    })
}

fuzz_target!(|input: Input| {
    let (_, inner) = dirs();
    for entry in std::fs::read_dir(inner).unwrap() {
        std::fs::remove_file(entry.unwrap().path()).unwrap();
    }
    for (id, text) in input.files.iter().take(8) {
        let plain = !id.is_empty() && !id.contains(['/', '\0']) && id != "." && id != "..";
        if plain && id.len() < 100 {
            std::fs::write(inner.join(format!("{id}_connectivity.json")), text).unwrap();
        }
    }
    let asked = input
        .asked
        .map(|ids| ids.into_iter().take(8).collect::<Vec<_>>());
    if let Ok(world) = World::load(inner, asked.as_deref()) {
        let names = world.scan_names();
        assert!(
            names.windows(2).all(|w| w[0] < w[1]),
            "not sorted: {names:?}"
        );
        for name in &names {
            // only an id with a separator could have loaded the bait outside the directory
            assert!(
                !name.contains(['/', '\\']) && name != "..",
                "scan id {name:?} reached a file outside the directory"
            );
            assert!(world.scan(name).is_ok());
        }
    }
});
