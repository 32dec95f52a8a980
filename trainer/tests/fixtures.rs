//! The committed golden fixtures are what the trainer produces today, byte for byte.
//! (If a deliberate change alters them, regenerate with
//! `cargo run --release -p gairl-trainer -- fixtures --out fixtures` and say why in the commit.)

#[test]
fn trainer_still_produces_the_committed_fixtures() {
    let dir = std::env::temp_dir().join(format!("gairl-fixtures-test-{}", std::process::id()));
    let files = gairl_trainer::fixtures::generate(&dir).unwrap();
    let committed = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../fixtures");
    assert_eq!(files.len(), 24);
    let mut differ = Vec::new();
    for f in &files {
        let new = std::fs::read(dir.join(f)).unwrap();
        let old = std::fs::read(committed.join(f)).unwrap_or_default();
        if new != old {
            differ.push(f.clone());
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
    assert!(
        differ.is_empty(),
        "regenerated fixtures differ from the committed ones: {differ:?}"
    );
}
