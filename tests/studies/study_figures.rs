//! Paper Fig. 4 from the shipped door scenario's cached models: the panels it has and the same
//! bytes twice.

use teleassist::studies::figures::{fig4, load_or_train_door};

use crate::support::root;

#[test]
fn fig4_has_the_learned_column_and_one_update_per_start_pose() {
    let root = root();
    let scratch = tempfile::tempdir().expect("tempdir");
    let cached = root.join("results/models");
    let models = if cached.join("door-feasibility/open-lever.json").is_file()
        && cached
            .join("door-feasibility/door-demonstrations.csv")
            .is_file()
    {
        cached
    } else {
        scratch.path().to_path_buf()
    };
    let scenario = root.join("scenarios/door-feasibility.toml");
    let (model, records) = load_or_train_door(&scenario, &models).expect("door models");
    assert_eq!(records.len(), 20);
    let figure = fig4(&model, &records).expect("fig4");
    // x, y, z by the learned column and one held-out reach from each of left, centre, right.
    assert_eq!((figure.rows, figure.cols), (3, 4));
    assert_eq!(figure.panels.len(), 12);
    for panel in &figure.panels {
        if panel.title.starts_with("held-out") {
            assert_eq!(panel.bars.len(), 1, "{}", panel.title);
        }
    }
    let png = figure.png().expect("png");
    assert!(png.starts_with(b"\x89PNG") && png.len() > 1000);
    assert_eq!(png, figure.png().expect("png"));
    let svg = figure.svg().expect("svg");
    assert!(svg.contains("held-out reach"));
    assert_eq!(svg, figure.svg().expect("svg"));
}
