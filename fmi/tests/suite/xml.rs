//! modelDescription.xml: unique names, indices of the ModelStructure, units.

use bgdsl_fmi::xml::{CsCaps, Description, Var};

fn var(name: &str, unit: Option<&'static str>) -> Var {
    Var {
        name: name.into(),
        unit,
        start: 0.0,
        description: None,
    }
}

fn attr<'a>(line: &'a str, key: &str) -> Option<&'a str> {
    let start = line.find(&format!(" {key}=\""))? + key.len() + 3;
    let end = line[start..].find('"')? + start;
    Some(&line[start..end])
}

#[test]
fn names_are_unique_and_the_structure_points_at_the_right_variables() {
    // Two states, one input, outputs `q` (also a state's name), `y`, `y` again.
    let d = Description {
        model_name: "m".into(),
        model_identifier: "m_s".into(),
        guid: "{1}".into(),
        description: "a & b".into(),
        states: vec![var("K[a.x]", Some("m")), var("q", None)],
        inputs: vec![var("load[a.x]", Some("N"))],
        outputs: vec![var("q", None), var("y", Some("m")), var("y", Some("m"))],
        constants: vec![],
        co_simulation: Some(CsCaps {
            variable_step: false,
        }),
        model_exchange: true,
        default_experiment: Some((0.0, 10.0, Some(0.1), Some(1e-8))),
    };
    let xml = d.to_xml();
    let vars: Vec<&str> = xml
        .lines()
        .filter(|l| l.contains("<ScalarVariable"))
        .collect();
    let names: Vec<&str> = vars.iter().map(|l| attr(l, "name").unwrap()).collect();
    assert_eq!(
        names,
        [
            "K[a.x]",
            "q (state)",
            "der(K[a.x])",
            "der(q)",
            "load[a.x]",
            "q",
            "y"
        ]
    );
    // The duplicate output keeps its value reference reserved (layout: 2 states, 2
    // derivatives, 1 input, then outputs 5, 6, 7).
    let vrs: Vec<&str> = vars
        .iter()
        .map(|l| attr(l, "valueReference").unwrap())
        .collect();
    assert_eq!(vrs, ["0", "1", "2", "3", "4", "5", "6"]);
    assert!(
        vars[2].contains(r#"<Real derivative="1" unit="m/s"/>"#),
        "{}",
        vars[2]
    );
    let structure = &xml[xml.find("<ModelStructure>").unwrap()..];
    let section = |tag: &str| -> Vec<usize> {
        let s = &structure[structure.find(&format!("<{tag}>")).unwrap()..];
        let s = &s[..s.find(&format!("</{tag}>")).unwrap()];
        s.lines()
            .filter_map(|l| attr(l, "index"))
            .map(|i| i.parse().unwrap())
            .collect()
    };
    assert_eq!(section("Outputs"), [6, 7]);
    assert_eq!(section("Derivatives"), [3, 4]);
    assert_eq!(section("InitialUnknowns"), [3, 4, 6, 7]);
    for i in section("Outputs") {
        assert!(vars[i - 1].contains(r#"causality="output""#));
    }
    assert!(xml.contains(r#"description="a &amp; b""#));
    assert!(xml.contains(r#"<Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>"#));
    assert!(xml.contains(r#"canHandleVariableCommunicationStepSize="false""#));
}
