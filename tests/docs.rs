//! The README and the code agree: the parameter table is the declarations' own.

use std::path::PathBuf;

fn readme() -> String {
    std::fs::read_to_string(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("README.md"))
        .expect("README.md is readable")
}

#[test]
fn readme_parameter_table_is_the_declared_one() {
    let readme = readme();
    let start = readme
        .find("| name | default (`drape`) |")
        .expect("the README has the parameter table");
    let end = readme[start..]
        .find("\n\n")
        .map_or(readme.len(), |e| start + e + 1);
    let written = &readme[start..end];
    let declared = drape::sim::params::markdown_table();
    if written != declared {
        let first = written
            .lines()
            .zip(declared.lines())
            .find(|(a, b)| a != b)
            .map(|(a, b)| format!("README: {a}\ncode:   {b}"))
            .unwrap_or_else(|| "the tables differ in length".into());
        panic!(
            "the README's parameter table is out of date (cargo run --example param_table \
             prints the declared one)\n{first}"
        );
    }
}

#[test]
fn every_widget_stays_inside_what_validation_accepts() {
    use drape::sim::param_table::FieldMut;
    use drape::sim::params::{spec, PARAM_SPECS};
    use drape::sim::Params;
    let mut p = Params::default();
    let mut widgets = 0;
    for s in PARAM_SPECS {
        let Some(w) = s.widget else { continue };
        widgets += 1;
        let field = p
            .field_mut(s.name)
            .expect("every declared field is found by name");
        match field {
            FieldMut::Bool(_) => assert!(w.span.is_none(), "{}: a checkbox has no span", s.name),
            _ => {
                let (lo, hi) = s.range.expect("a slider's field has a range");
                let (a, b) = w.span.map_or((lo, hi), |(a, b)| (a / w.scale, b / w.scale));
                assert!(
                    a >= lo && b <= hi && a < b,
                    "{}: slider {a}..={b} outside the field's range {lo}..={hi}",
                    s.name
                );
            }
        }
    }
    assert!(
        widgets >= 30,
        "the panel's controls come from the table ({widgets})"
    );
    assert!(spec("no_such_field").is_none());
}

#[test]
fn enums_parse_by_name_with_typed_errors() {
    use drape::sim::params::UnknownVariant;
    use drape::sim::{Attachment, Integrator, Method};
    for &m in Method::ALL {
        assert_eq!(m.name().parse::<Method>(), Ok(m));
    }
    assert_eq!("edge".parse::<Attachment>(), Ok(Attachment::Edge));
    assert_eq!(" xpbd ".parse::<Integrator>(), Ok(Integrator::Xpbd));
    let e: UnknownVariant = "verlet".parse::<Integrator>().unwrap_err();
    assert_eq!(e.kind, "integrator");
    assert_eq!(e.value, "verlet");
    assert_eq!(e.allowed, "kang, explicit, xpbd");
    assert_eq!(
        e.to_string(),
        "unknown integrator 'verlet'; allowed: kang, explicit, xpbd"
    );
}

#[test]
fn only_the_mesh_group_rebuilds() {
    use drape::sim::param_table::Group;
    use drape::sim::params::PARAM_SPECS;
    use drape::sim::Params;
    let base = Params::default();
    for s in PARAM_SPECS {
        let mut other = base.clone();
        let text = match s.name {
            "attachment" => "edge".to_string(),
            "integrator" => "xpbd".to_string(),
            _ => match base.field_text(s.name).unwrap().as_str() {
                "true" => "false".into(),
                "false" => "true".into(),
                // Any other valid value: the range's upper end, or one more for a seed.
                v => Params::range_text(s.name)
                    .map(|r| r.rsplit(' ').next().unwrap().to_string())
                    .unwrap_or_else(|| format!("{}", v.parse::<u64>().unwrap() + 1)),
            },
        };
        other
            .set(s.name, &text)
            .unwrap_or_else(|e| panic!("{} = {text}: {e}", s.name));
        assert_ne!(other, base, "{} = {text} changed nothing", s.name);
        assert_eq!(
            base.needs_rebuild(&other),
            s.group == Group::Mesh,
            "{} ({:?})",
            s.name,
            s.group
        );
    }
}
