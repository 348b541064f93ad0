//! The side panel: method and stage switches, every parameter as a live control with a
//! tooltip saying what it does to the cloth, statistics with plots, and the buttons.

use crate::app::viewer::{DragMode, Viewer};
use crate::render::ViewMode;
use crate::sim::params::range;
use crate::sim::{Attachment, Integrator, Method, Params};
use egui::{Slider, Ui};
use std::path::PathBuf;

/// Panel state that is not the viewer's: the preset path, pending button actions.
#[derive(Debug, Clone)]
pub struct PanelState {
    /// Where Save and Load preset write and read (RON).
    pub preset_path: String,
    /// Set when the Screenshot button was pressed; the window takes it.
    pub screenshot_requested: bool,
    /// The panel is shown.
    pub open: bool,
    /// Mesh size being edited; applied when the slider is released (a rebuild).
    pending_mesh: Option<(usize, usize)>,
}

impl Default for PanelState {
    fn default() -> Self {
        PanelState {
            preset_path: "drape-preset.ron".into(),
            screenshot_requested: false,
            open: true,
            pending_mesh: None,
        }
    }
}

/// Show the panel on the right of `ui`; returns its screen rectangle (points) if open.
pub fn side_panel(ui: &mut Ui, viewer: &mut Viewer, state: &mut PanelState) -> Option<egui::Rect> {
    if !state.open {
        return None;
    }
    let response = egui::Panel::right("drape-panel")
        .resizable(true)
        .default_size(330.0)
        .show(ui, |ui| {
            status_line(ui, viewer);
            ui.separator();
            egui::ScrollArea::vertical().show(ui, |ui| panel_contents(ui, viewer, state));
        });
    Some(response.response.rect)
}

/// A slider for one `f32` parameter with its range and tooltip; true when it changed.
fn param_slider(
    ui: &mut Ui,
    value: &mut f32,
    r: std::ops::RangeInclusive<f32>,
    label: &str,
    tip: &str,
    log: bool,
) -> bool {
    ui.add(
        Slider::new(value, r)
            .text(label)
            .logarithmic(log)
            .clamping(egui::SliderClamping::Always),
    )
    .on_hover_text(tip)
    .changed()
}

/// The panel's contents, for the window and for tests (egui_kittest).
pub fn panel_contents(ui: &mut Ui, viewer: &mut Viewer, state: &mut PanelState) {
    let mut p = viewer.params.clone();
    let mut changed = false;

    ui.heading("drape");
    ui.horizontal(|ui| {
        let pause = if viewer.paused { "Resume" } else { "Pause" };
        if ui
            .button(pause)
            .on_hover_text("Stop or restart the simulation (Space)")
            .clicked()
        {
            viewer.paused = !viewer.paused;
        }
        if ui
            .button("Step")
            .on_hover_text("Advance one frame while paused (N)")
            .clicked()
        {
            viewer.paused = true;
            viewer.step_now();
        }
        if ui
            .button("Reset")
            .on_hover_text("Put the flag back at rest on its pole (R)")
            .clicked()
        {
            viewer.reset();
        }
        if ui
            .button("Release")
            .on_hover_text(
                "Let the cloth go of the pole: it falls to the ground (L; Reset puts it back)",
            )
            .clicked()
        {
            viewer.sim.release();
        }
        if ui
            .button("Screenshot")
            .on_hover_text("Save the window as a PNG (F12)")
            .clicked()
        {
            state.screenshot_requested = true;
        }
    });
    if let Some(m) = &viewer.message {
        ui.colored_label(egui::Color32::from_rgb(230, 180, 60), m);
    }

    ui.separator();
    ui.label("Method");
    let method = p.method();
    egui::ComboBox::from_id_salt("method")
        .selected_text(method.map_or("custom", Method::name))
        .show_ui(ui, |ui| {
            for m in Method::ALL {
                if ui
                    .selectable_label(method == Some(m), m.name())
                    .on_hover_text(method_tip(m))
                    .clicked()
                {
                    p.apply_method(m);
                    changed = true;
                }
            }
        })
        .response
        .on_hover_text("A preset of the stages: the paper's method or one of its baselines");
    ui.horizontal_wrapped(|ui| {
        changed |= ui
            .checkbox(&mut p.distribution, "distribution")
            .on_hover_text("Share strong forces on the pole with the whole cloth (paper §3.1)")
            .changed();
        changed |= ui
            .checkbox(&mut p.smoothing, "smoothing")
            .on_hover_text("Angle smoothing against zigzags (paper eq. 7)")
            .changed();
        changed |= ui
            .checkbox(&mut p.constraints, "constraints")
            .on_hover_text("Provot's pass: no spring stretches more than τc")
            .changed();
        changed |= ui
            .checkbox(&mut p.tethers, "tethers")
            .on_hover_text("Long-range attachments: the flag cannot sag further than τc from the pole (an addition)")
            .changed();
        changed |= ui
            .checkbox(&mut p.explicit_external, "explicit forces")
            .on_hover_text("Kang's step treats only the springs; gravity, air and the pole's push act in full (without this a stiff flag falls in slow motion)")
            .changed();
        changed |= ui
            .checkbox(&mut p.pass_last, "pass last")
            .on_hover_text("The constraint pass runs after smoothing and contacts, so the strain limit holds in the drawn frame")
            .changed();
        changed |= ui
            .checkbox(&mut p.outward, "outward")
            .on_hover_text("The pass takes the springs along rows from the hoist out, so a correction crosses the width in one sweep")
            .changed();
        changed |= ui
            .checkbox(&mut p.mesh_scaling, "mesh scaling")
            .on_hover_text("Sub-steps and bend springs follow the mesh, so a finer mesh is the same cloth, not a softer one")
            .changed();
        let mut explicit = p.integrator == Integrator::Explicit;
        if ui
            .checkbox(&mut explicit, "explicit")
            .on_hover_text("Symplectic Euler instead of Kang's implicit step: shows why the implicit step matters")
            .changed()
        {
            p.integrator = if explicit { Integrator::Explicit } else { Integrator::Kang };
            changed = true;
        }
    });

    ui.horizontal_wrapped(|ui| {
        changed |= ui
            .checkbox(&mut p.self_collision, "self-collision")
            .on_hover_text("Layers keep the thickness apart, so the cloth does not pass through itself (an addition; experimental, see the README)")
            .changed();
        changed |= ui
            .checkbox(&mut p.solid_pole, "solid pole")
            .on_hover_text("The cloth's edges are held out of the pole too, not only its points; pole and ground get friction")
            .changed();
    });
    if p.self_collision || p.solid_pole {
        changed |= param_slider(
            ui,
            &mut p.thickness,
            range::THICKNESS,
            "thickness (m)",
            "The least distance kept between two layers of cloth",
            true,
        );
        changed |= param_slider(
            ui,
            &mut p.friction,
            range::FRICTION,
            "friction",
            "Coulomb friction of the cloth on itself and on the ground: higher makes layers stick",
            false,
        );
        changed |= param_slider(
            ui,
            &mut p.pole_friction,
            range::FRICTION,
            "pole friction",
            "Coulomb friction on the pole: low lets a flag wrapped round the pole unwind in the wind",
            false,
        );
    }

    ui.separator();
    ui.label("Solver");
    changed |= param_slider(
        ui,
        &mut p.alpha,
        range::ALPHA,
        "α (smoothing)",
        "Eq. 7: the weight a point keeps of itself. 1 = no smoothing; lower smooths zigzags harder",
        false,
    );
    changed |= param_slider(ui, &mut p.mu, 0.0..=500.0, "μ (m/s²)", "Minimum acceleration: force on the pole beyond m·μ is shared by the whole cloth, so a lower μ makes the flag follow the pole more rigidly", false);
    changed |= param_slider(ui, &mut p.k, 0.001..=100.0, "k (N/m)", "Spring stiffness: higher resists stretch, but Kang's step grows sluggish when h²k outweighs a point's mass", true);
    let material = p.material();
    ui.label(format!(
        "material: stretch {:.3} N/m, bending {:.2e} N·m, {:.3} kg/m²",
        material.stretch_modulus, material.bending_modulus, material.area_density
    ))
    .on_hover_text(
        "What the springs amount to as a cloth: the same at any mesh size with mesh scaling on",
    );
    if p.mesh_scaling {
        changed |= param_slider(ui, &mut p.bend_modulus, 1.0e-8..=1.0e-2, "bending (N·m)", "Bending modulus: each bend spring gets it over the cell size squared, so folds keep their stiffness at any mesh", true);
    }
    if p.integrator == Integrator::Xpbd {
        changed |= param_slider(
            ui,
            &mut p.compliance,
            0.0..=0.1,
            "compliance (m/N)",
            "XPBD stretch compliance: 0 is inextensible",
            false,
        );
        changed |= param_slider(
            ui,
            &mut p.bend_compliance,
            1.0..=1.0e8,
            "bend compliance (1/N·m)",
            "XPBD bending compliance: higher folds more easily",
            true,
        );
    }
    changed |= param_slider(
        ui,
        &mut p.pass_margin,
        range::PASS_MARGIN,
        "pass margin",
        "Share of τc the constraint pass keeps in reserve: it holds springs to τc·(1 − margin), so what a capped pass leaves over stays under τc",
        false,
    );
    changed |= param_slider(
        ui,
        &mut p.tau_c,
        range::TAU_C,
        "τc",
        "Critical deformation rate: springs may stretch at most this fraction",
        false,
    );
    let mut iterations = p.max_iterations;
    if ui
        .add(
            Slider::new(&mut iterations, 1..=1000)
                .text("iteration cap")
                .logarithmic(true),
        )
        .on_hover_text(
            "Most constraint passes per step: more holds the flag tighter, and costs time",
        )
        .changed()
    {
        p.max_iterations = iterations;
        changed = true;
    }
    let (mut nx, mut ny) = state.pending_mesh.unwrap_or((p.nx, p.ny));
    let rx = ui
        .add(
            Slider::new(&mut nx, 2..=512)
                .text("mesh nx")
                .logarithmic(true),
        )
        .on_hover_text("Mass points along the width; changing it rebuilds the cloth");
    let ry = ui
        .add(
            Slider::new(&mut ny, 2..=512)
                .text("mesh ny")
                .logarithmic(true),
        )
        .on_hover_text("Mass points along the height; changing it rebuilds the cloth");
    if rx.changed() || ry.changed() {
        state.pending_mesh = Some((nx, ny));
    }
    // Rebuild once the slider is let go (or was set without a drag), not on every tick.
    if rx.drag_stopped() || ry.drag_stopped() || !(rx.dragged() || ry.dragged()) {
        if let Some((nx, ny)) = state.pending_mesh.take() {
            p.nx = nx;
            p.ny = ny;
            changed = true;
        }
    }
    let mut h_ms = p.time_step * 1000.0;
    if ui
        .add(Slider::new(&mut h_ms, 5.0..=100.0).text("time step (ms)"))
        .on_hover_text(
            "Frame time h: the paper steps once per frame; larger is cheaper and less accurate",
        )
        .changed()
    {
        p.time_step = h_ms / 1000.0;
        changed = true;
    }
    let mut substeps = p.substeps;
    if ui
        .add(Slider::new(&mut substeps, range::SUBSTEPS).text("substeps"))
        .on_hover_text("Steps per frame (at 50 points across with mesh scaling): more is stiffer and more accurate, and costs time")
        .changed()
    {
        p.substeps = substeps;
        changed = true;
    }
    if p.mesh_scaling
        && (p.effective_substeps() != p.substeps || p.effective_iterations() != p.max_iterations)
    {
        ui.label(format!(
            "at this mesh: {} sub-steps of {} iteration(s)",
            p.effective_substeps(),
            p.effective_iterations()
        ));
    }
    let mut wind_every = p.wind_every;
    if ui
        .add(Slider::new(&mut wind_every, 1..=8).text("wind every"))
        .on_hover_text("Sub-steps between updates of the air's forces, held in between: fewer updates cost less")
        .changed()
    {
        p.wind_every = wind_every;
        changed = true;
    }

    ui.separator();
    ui.label("Cloth and air");
    changed |= param_slider(
        ui,
        &mut p.mass,
        0.01..=5.0,
        "mass (kg)",
        "Total mass of the flag: heavier cloth hangs lower and needs more force to move",
        true,
    );
    changed |= param_slider(
        ui,
        &mut p.damping,
        0.0..=0.01,
        "damping",
        "Spring damping (N·s/m): calms oscillation along the springs",
        false,
    );
    changed |= param_slider(
        ui,
        &mut p.gravity,
        range::GRAVITY,
        "gravity (m/s²)",
        "Pulls every point down",
        false,
    );
    changed |= param_slider(
        ui,
        &mut p.air_drag,
        range::AIR_DRAG,
        "air drag (1/s)",
        "Slows every point, as thick air would",
        false,
    );
    changed |= param_slider(
        ui,
        &mut p.wind_speed,
        0.0..=20.0,
        "wind (m/s)",
        "Mean wind speed: the flag streams out and flutters",
        false,
    );
    changed |= param_slider(
        ui,
        &mut p.wind_direction,
        -180.0..=180.0,
        "wind heading (°)",
        "Where the wind blows: 0 is straight away from the pole",
        false,
    );
    changed |= param_slider(
        ui,
        &mut p.wind_gust,
        range::WIND_GUST,
        "gusts",
        "How much the wind varies: 0 is steady",
        false,
    );
    changed |= param_slider(
        ui,
        &mut p.aero,
        range::AERO,
        "aero (½ρC)",
        "How hard the air pushes on the cloth",
        false,
    );
    ui.horizontal(|ui| {
        ui.label("attached")
            .on_hover_text("Which points of the hoist edge hold the flag on the pole");
        changed |= ui
            .radio_value(&mut p.attachment, Attachment::Corners, "2 points")
            .changed();
        changed |= ui
            .radio_value(&mut p.attachment, Attachment::Edge, "whole edge")
            .changed();
    });

    ui.separator();
    ui.label("Mouse and view");
    ui.horizontal(|ui| {
        ui.label("pole drag").on_hover_text("Follow: the pole goes where you drag it. Force: the drag sets a force on the pole, as in the paper's Fig. 3");
        ui.radio_value(&mut viewer.drag_mode, DragMode::Follow, "follow");
        ui.radio_value(&mut viewer.drag_mode, DragMode::Force, "force");
    });
    ui.add(
        Slider::new(&mut viewer.force_gain, 0.001..=200.0)
            .text("force gain (N/m)")
            .logarithmic(true),
    )
    .on_hover_text("In force mode: newtons of force per metre of drag");
    ui.horizontal(|ui| {
        ui.label("view");
        ui.radio_value(&mut viewer.view, ViewMode::Shaded, "shaded")
            .on_hover_text("Textured and lit");
        ui.radio_value(&mut viewer.view, ViewMode::Strain, "strain")
            .on_hover_text("Colour by local stretch: blue at rest, yellow at τc, red at 2τc (V)");
        ui.checkbox(&mut viewer.wireframe, "wireframe")
            .on_hover_text("Draw the grid lines (W)");
    });

    if changed {
        viewer.params = p;
        if let Err(e) = viewer.apply_params() {
            viewer.message = Some(e.to_string());
        }
    }

    ui.separator();
    stats(ui, viewer);

    ui.separator();
    ui.label("Preset");
    ui.text_edit_singleline(&mut state.preset_path)
        .on_hover_text("A RON file holding every parameter");
    ui.horizontal(|ui| {
        if ui.button("Save preset").clicked() {
            viewer.message = Some(
                match save_preset(&viewer.params, &PathBuf::from(&state.preset_path)) {
                    Ok(()) => format!("saved {}", state.preset_path),
                    Err(e) => e,
                },
            );
        }
        if ui.button("Load preset").clicked() {
            match load_preset(&PathBuf::from(&state.preset_path)) {
                Ok(params) => {
                    viewer.params = params;
                    viewer.message = Some(match viewer.apply_params() {
                        Ok(()) => format!("loaded {}", state.preset_path),
                        Err(e) => e.to_string(),
                    });
                }
                Err(e) => viewer.message = Some(e),
            }
        }
    });
}

fn method_tip(m: Method) -> &'static str {
    match m {
        Method::Drape => {
            "The paper's four stages in small steps, tuned to hold τc and fall like cloth (default)"
        }
        Method::Xpbd => "XPBD, many sub-steps of one iteration: today's real-time cloth",
        Method::Paper => "Distribution + Kang + Provot capped at 10 + smoothing",
        Method::Provot => "Kang + Provot to convergence (cap 200): the paper's baseline",
        Method::Explicit => "Symplectic Euler + Provot: the explicit baseline",
    }
}

/// Share of springs over τc above which the status line shows it in warning colours.
pub const OVER_TAU_WARNING: f32 = 0.01;

/// The numbers a user watches, in one line that stays at the top of the panel whatever the
/// window's height: display fps, solver ms per step, the share of springs over τc
/// (coloured above [`OVER_TAU_WARNING`]) and the method.
pub fn status_line(ui: &mut Ui, viewer: &Viewer) {
    let s = &viewer.stats;
    let over = s.metrics.superelastic_fraction;
    let method = viewer.params.method().map_or("custom", Method::name);
    ui.horizontal_wrapped(|ui| {
        ui.label(format!("{:.0} fps", s.fps))
            .on_hover_text("Display frames per second");
        ui.label(format!("solver {:.2} ms", s.report.times.total() * 1e3))
            .on_hover_text("Solver time of the last step (one frame of simulated time)");
        let text = format!("{:.1} % over τc", over * 100.0);
        let over_label = if over > OVER_TAU_WARNING {
            ui.colored_label(egui::Color32::from_rgb(235, 90, 60), text)
        } else {
            ui.colored_label(egui::Color32::from_rgb(90, 190, 110), text)
        };
        over_label.on_hover_text(
            "Structural springs stretched past τc: the share a user sees as rubber (red above 1 %)",
        );
        ui.strong(method)
            .on_hover_text("The method (preset) running");
    });
}

fn stats(ui: &mut Ui, viewer: &Viewer) {
    let s = &viewer.stats;
    let t = s.report.times;
    let m = &s.metrics;
    ui.label(format!(
        "springs over τc {:.1} %, max strain {:.3} (τc {:.2})",
        m.superelastic_fraction * 100.0,
        m.max_strain,
        viewer.sim.params().tau_c
    ));
    ui.label(format!(
        "{:.0} fps, frame {:.1} ms, {} step(s){}",
        s.fps,
        s.frame_ms.back().copied().unwrap_or(0.0),
        s.steps_last_frame,
        if viewer.slow_motion {
            "  SLOW MOTION"
        } else {
            ""
        }
    ));
    ui.label(format!(
        "solver {:.2} ms: forces {:.2}, distribution {:.2}, integration {:.2}, constraints {:.2}, smoothing {:.2}, contacts {:.2}, self-collision {:.2}",
        t.total() * 1e3,
        t.forces * 1e3,
        t.distribution * 1e3,
        t.integration * 1e3,
        t.constraints * 1e3,
        t.smoothing * 1e3,
        t.contacts * 1e3,
        t.self_collision * 1e3
    ));
    ui.label(format!(
        "self-intersections {}, pole crossings {}",
        m.self_intersections, m.pole_crossings
    ))
    .on_hover_text("Edge–triangle pairs of the cloth through itself, and cloth edges through the pole, counted exactly");
    ui.label(format!(
        "iterations {}{} over {} sub-steps, zigzag {:.3} rad",
        s.report.constraint_iterations,
        if s.report.converged || s.report.constraint_iterations == 0 {
            ""
        } else {
            " (capped)"
        },
        viewer.sim.params().effective_substeps(),
        m.zigzag
    ));
    ui.label(format!(
        "energy {:.4} J (kinetic {:.4}, spring {:.4}, gravity {:.3}); recoveries {}",
        m.total_energy(),
        m.kinetic_energy,
        m.spring_energy,
        m.gravity_energy,
        viewer.sim.recoveries()
    ));
    let frame_ms: Vec<f32> = s.frame_ms.iter().copied().collect();
    let strain: Vec<f32> = s.max_strain.iter().copied().collect();
    history_plot(ui, "frame ms", &frame_ms, None);
    history_plot(
        ui,
        "max strain",
        &strain,
        Some(f64::from(viewer.sim.params().tau_c)),
    );
}

/// A small scrolling plot of `values` (oldest first), with an optional reference line.
fn history_plot(ui: &mut Ui, label: &str, values: &[f32], reference: Option<f64>) {
    egui_plot::Plot::new(label)
        .height(70.0)
        .allow_drag(false)
        .allow_zoom(false)
        .allow_scroll(false)
        .include_y(0.0)
        .show_axes([false, true])
        .y_axis_label(label)
        .show(ui, |plot| {
            plot.line(egui_plot::Line::new(
                label,
                egui_plot::PlotPoints::from_ys_f32(values),
            ));
            if let Some(y) = reference {
                plot.hline(egui_plot::HLine::new("τc", y));
            }
        });
}

/// Write every parameter to `path` as RON.
pub fn save_preset(params: &Params, path: &std::path::Path) -> Result<(), String> {
    let text = ron::ser::to_string_pretty(params, ron::ser::PrettyConfig::default())
        .map_err(|e| format!("cannot save preset: {e}"))?;
    std::fs::write(path, text).map_err(|e| format!("cannot save preset {}: {e}", path.display()))
}

/// Read a preset; a corrupt or out-of-range one is an error and changes nothing.
pub fn load_preset(path: &std::path::Path) -> Result<Params, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot load preset {}: {e}", path.display()))?;
    let params: Params =
        ron::from_str(&text).map_err(|e| crate::app::settings::ron_error(path, &e))?;
    params
        .validate()
        .map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(params)
}
