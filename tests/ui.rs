//! The side panel with egui_kittest: its widgets change the solver's parameters; a snapshot
//! of the panel.

use drape::model::viewer::Viewer;
use drape::sim::Params;
use drape::ui::{panel_contents, PanelState};
use egui_kittest::kittest::Queryable;
use egui_kittest::Harness;

type State = (Viewer, PanelState);

fn harness() -> Harness<'static, State> {
    harness_of(Params::default())
}

/// The panel of a viewer of `params`.
fn harness_of(params: Params) -> Harness<'static, State> {
    let viewer = Viewer::new(params).unwrap();
    let mut h = Harness::builder()
        .with_size(egui::vec2(360.0, 1500.0))
        .build_ui_state(
            |ui, state: &mut State| panel_contents(ui, &mut state.0, &mut state.1),
            (viewer, PanelState::default()),
        );
    drape::ui::install_fonts(&h.ctx);
    h.run();
    h
}

fn set_slider(h: &mut Harness<'static, State>, label: &str, value: f64) {
    h.get_by_role_and_label(egui::accesskit::Role::Slider, label)
        .set_value_accesskit(value);
    h.run();
}

#[test]
fn sliders_change_the_solvers_parameters() {
    let mut h = harness();
    set_slider(&mut h, "α (smoothing)", 0.5);
    set_slider(&mut h, "μ (m/s²)", 40.0);
    set_slider(&mut h, "k (N/m)", 0.2);
    let (viewer, _) = h.state();
    assert_eq!(viewer.sim.params().alpha, 0.5);
    assert_eq!(viewer.sim.params().mu, 40.0);
    assert!(
        (viewer.sim.params().k - 0.2).abs() < 1e-6,
        "k = {}",
        viewer.sim.params().k
    );
    assert_eq!(viewer.sim.grid().nx, 50);

    set_slider(&mut h, "mesh nx", 20.0);
    set_slider(&mut h, "mesh ny", 30.0);
    let (viewer, _) = h.state();
    assert_eq!((viewer.sim.params().nx, viewer.sim.params().ny), (20, 30));
    assert_eq!(viewer.sim.positions().len(), 600, "the mesh was rebuilt");
}

/// Unfold the panel's Advanced section.
fn open_advanced(h: &mut Harness<'static, State>) {
    h.get_by_label_contains("Advanced").click();
    h.run();
}

#[test]
fn switches_and_method_change_the_stages() {
    let mut h = harness();
    assert!(
        h.query_by_label("smoothing").is_none(),
        "the stage switches start folded away"
    );
    open_advanced(&mut h);
    h.get_by_label("smoothing").click();
    h.run();
    assert!(!h.state().0.sim.params().smoothing);
    h.get_by_label("distribution").click();
    h.run();
    let p = h.state().0.sim.params().clone();
    assert!(!p.distribution);
    assert_eq!(p.method(), None, "no preset matches any more");
    h.get_by_label("explicit").click();
    h.run();
    assert_eq!(
        h.state().0.sim.params().integrator,
        drape::sim::Integrator::Explicit
    );
    h.get_by_label("Pause").click();
    h.run();
    assert!(h.state().0.paused);
}

#[test]
fn parameter_files_load_and_a_corrupt_one_changes_nothing() {
    let dir = std::env::temp_dir().join(format!("drape-ui-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let corrupt = dir.join("corrupt.ron");
    std::fs::write(&corrupt, "(k: 0.3, alpha: ").unwrap();
    let mut h = harness();
    let before = h.state().0.sim.params().clone();
    h.state_mut().1.params_path = corrupt.display().to_string();
    h.get_by_label("Load parameters").click();
    h.run();
    assert_eq!(
        h.state().0.sim.params(),
        &before,
        "a corrupt preset changes nothing"
    );
    assert!(
        h.state()
            .0
            .message
            .as_deref()
            .is_some_and(|m| m.contains("corrupt.ron:1:")),
        "{:?}",
        h.state().0.message
    );

    let good = dir.join("good.ron");
    let p = Params {
        alpha: 0.42,
        nx: 24,
        ..Params::default()
    };
    drape::ui::panel::save_params(&p, &good).unwrap();
    h.state_mut().1.params_path = good.display().to_string();
    h.get_by_label("Load parameters").click();
    h.run();
    assert_eq!(
        h.state().0.sim.params(),
        &p,
        "a loaded preset restores every parameter"
    );
    let out_of_range = dir.join("bad-range.ron");
    std::fs::write(&out_of_range, "(alpha: 3.0)").unwrap();
    h.state_mut().1.params_path = out_of_range.display().to_string();
    h.get_by_label("Load parameters").click();
    h.run();
    assert_eq!(h.state().0.sim.params(), &p);
    assert!(h
        .state()
        .0
        .message
        .as_deref()
        .is_some_and(|m| m.contains("alpha = 3")));
}

#[test]
fn every_parameter_with_a_widget_is_placed_exactly_once() {
    use drape::sim::params::{FieldMut, PARAM_SPECS};
    // Every stage a knob belongs to is on, so every knob is shown.
    let mut p = Params::default();
    for (name, value) in [
        ("self_collision", "true"),
        ("solid_pole", "true"),
        ("integrator", "xpbd"),
        ("mesh_scaling", "true"),
        ("effort_follows_load", "true"),
    ] {
        p.set(name, value).unwrap();
    }
    let viewer = Viewer::new(p.clone()).unwrap();
    let mut h = Harness::builder()
        .with_size(egui::vec2(360.0, 2400.0))
        .build_ui_state(
            |ui, state: &mut State| panel_contents(ui, &mut state.0, &mut state.1),
            (viewer, PanelState::default()),
        );
    h.run();
    open_advanced(&mut h);
    let mut placed = 0;
    for spec in PARAM_SPECS {
        let Some(widget) = spec.widget else { continue };
        assert!(
            (widget.shown)(&p),
            "{} is shown with every stage on",
            spec.name
        );
        let role = match p.clone().field_mut(spec.name) {
            Some(FieldMut::Bool(_)) => egui::accesskit::Role::CheckBox,
            _ => egui::accesskit::Role::Slider,
        };
        let found = h.query_all_by_role_and_label(role, widget.label).count();
        assert_eq!(
            found, 1,
            "{} ({}) is on the panel once",
            spec.name, widget.label
        );
        placed += 1;
    }
    assert!(placed > 40, "{placed} parameters have a control");
}

#[test]
fn panel_snapshot() {
    let mut h = harness();
    h.snapshot("panel");
}

#[test]
fn the_status_line_stays_in_view_at_a_760_pixel_window() {
    let mut viewer = Viewer::new(Params::default()).unwrap();
    viewer.stats.fps = 60.0;
    viewer.stats.metrics.superelastic_fraction = 0.034;
    let mut h = Harness::builder()
        .with_size(egui::vec2(1280.0, 760.0))
        .build_ui_state(
            |ui, state: &mut State| {
                drape::ui::side_panel(ui, &mut state.0, &mut state.1);
            },
            (viewer, PanelState::default()),
        );
    drape::ui::install_fonts(&h.ctx);
    h.run();
    for text in ["60 fps", "solver", "3.4 % over τc", "drape"] {
        let r = h
            .get_all_by_label_contains(text)
            .map(|n| n.rect())
            .min_by(|a, b| a.top().total_cmp(&b.top()))
            .unwrap();
        assert!(r.bottom() <= 760.0 && r.top() >= 0.0, "{text} at {r:?}");
        assert!(r.top() < 80.0, "{text} sits at the top: {r:?}");
    }
}

#[test]
fn the_counts_taken_name_only_what_raised_them() {
    // A 100 x 100 flag under mesh scaling takes more passes (the coarse levels keep the
    // sub-steps); contact is off, so only mesh scaling is named.
    let mut params = Params::default();
    params.set("nx", "100").unwrap();
    params.set("ny", "100").unwrap();
    let h = harness_of(params);
    assert!(h
        .query_by_label_contains("taken (mesh scaling): 12 sub-steps of 4 iteration(s)")
        .is_some());
    assert!(h.query_by_label_contains("contact)").is_none());
}

#[test]
fn a_replayed_comparison_shows_its_settings_in_the_compare_field() {
    let mut h = harness();
    let scenario = drape::model::scenario::Scenario {
        frames: 3,
        compare: Some("alpha=1".into()),
        ..Default::default()
    };
    h.state_mut().0.play(scenario).unwrap();
    h.run();
    assert_eq!(h.state().1.compare_text, "alpha=1");
    assert!(h.query_by_label("Compare").is_some());
}

#[test]
fn the_fabric_menu_makes_the_cloth_a_fabric_and_names_it() {
    let mut h = harness();
    h.get_by_value("custom").click();
    h.run();
    h.get_by_label("denim").click();
    h.run();
    let p = h.state().0.sim.params().clone();
    assert_eq!(p.fabric(), Some(drape::sim::Fabric::Denim));
    assert_eq!(
        p.method(),
        Some(drape::sim::Method::Drape),
        "the method stays"
    );
    assert!(
        h.query_by_value("denim").is_some(),
        "the menu names the fabric"
    );
    set_slider(&mut h, "mass (kg)", 0.5);
    assert_eq!(h.state().0.sim.params().fabric(), None);
    assert!(
        h.query_by_value("custom").is_some(),
        "changed by hand it is custom"
    );
}
