//! Resolving a parsed `SystemStructure.ssd` into a [`SystemSpec`]: components with their FMU
//! files, parameter bindings (inline or from `.ssv` files), connections, the experiment.

use super::*;
use crate::master::archive;

fn parse_value(p: &SsvParameter, origin: &str) -> Result<Value, Error> {
    let bad = |ty: &str, v: &str| Error::Config(format!("{origin}: parameter {}: {v:?} is not a valid {ty}", p.name));
    if let Some(v) = &p.real {
        return v.value.trim().parse::<f64>().map(Value::Real).map_err(|_| bad("Real", &v.value));
    }
    if let Some(v) = &p.integer {
        return v.value.trim().parse::<i32>().map(Value::Integer).map_err(|_| bad("Integer", &v.value));
    }
    if let Some(v) = &p.boolean {
        return match v.value.trim() {
            "true" | "1" => Ok(Value::Boolean(true)),
            "false" | "0" => Ok(Value::Boolean(false)),
            other => Err(bad("Boolean", other)),
        };
    }
    if let Some(v) = &p.string {
        return Ok(Value::String(v.value.clone()));
    }
    config(format!("{origin}: parameter {} has no Real, Integer, Boolean or String value", p.name))
}

/// The parameter sets of a binding list, as (name, value, origin).
fn binding_values(
    bindings: &Option<SsdParameterBindings>,
    owner: &str,
    ssd: &Path,
    base: &Path,
) -> Result<Vec<(String, Value, String)>, Error> {
    let mut out = Vec::new();
    let Some(bindings) = bindings else { return Ok(out) };
    for (i, b) in bindings.bindings.iter().enumerate() {
        let origin = format!("{}: {owner}: ParameterBinding {}", ssd.display(), i + 1);
        if b.mapping.is_some() {
            return config(format!("{origin}: ParameterMapping is not supported"));
        }
        if b.prefix.as_deref().is_some_and(|p| !p.is_empty()) {
            return config(format!("{origin}: the prefix attribute is not supported"));
        }
        if let Some(t) = &b.mime_type {
            if t != "application/x-ssp-parameter-set" {
                return config(format!("{origin}: parameter source type {t:?} is not supported"));
            }
        }
        let external;
        let set = match (&b.source, &b.values) {
            (Some(_), Some(_)) => return config(format!("{origin}: has both a source and inline ParameterValues")),
            (Some(src), None) => {
                archive::check_relative_source(src).map_err(|e| Error::Config(format!("{origin}: {e}")))?;
                let path = base.join(src);
                let text = archive::read_xml_file(&path)
                    .map_err(|e| Error::Config(format!("{origin}: parameter file {e}")))?;
                external = parse_xml::<SsvParameterSet>(&text, &path)?;
                &external
            }
            (None, Some(v)) => &v.set,
            (None, None) => continue,
        };
        for p in set.parameters.iter().flat_map(|ps| &ps.parameters) {
            out.push((p.name.clone(), parse_value(p, &origin)?, origin.clone()));
        }
    }
    Ok(out)
}

/// The ssd as a [`SystemSpec`], in named steps: what the system may hold, its components
/// (each FMU found), the parameter bindings, the connections, the experiment.
pub(super) fn resolve(doc: SsdDocument, ssd: &Path, base: &Path, fmu_dir: Option<&Path>) -> Result<SystemSpec, Error> {
    let where_ = ssd.display().to_string();
    if !doc.version.starts_with("1.0") {
        log::warn!("{where_}: SSP version {:?}; this master implements SSP 1.0", doc.version);
    }
    let mut system = doc.system;
    let elements = system.elements.take().unwrap_or_default();
    check_supported(&system, &elements, &where_)?;
    let components = resolve_components(&elements, &where_, base, fmu_dir)?;
    let parameters = resolve_bindings(&system, &elements, &components, ssd, base)?;
    let connections = resolve_connections(&system, &components, &where_)?;
    let experiment = match doc.default_experiment {
        Some(de) => resolve_experiment(&de, &where_)?,
        None => ExperimentSpec::default(),
    };
    Ok(SystemSpec { name: doc.name, components, connections, parameters, experiment })
}

/// Refuses what this master does not support (system connectors, nested systems, signal
/// dictionaries) and a system without components.
fn check_supported(system: &SsdSystem, elements: &SsdElements, where_: &str) -> Result<(), Error> {
    if system.connectors.as_ref().is_some_and(|c| !c.connectors.is_empty()) {
        return config(format!("{where_}: system {}: system-level connectors are not supported", system.name));
    }
    if !elements.systems.is_empty() {
        return config(format!("{where_}: system {}: nested systems are not supported", system.name));
    }
    if !elements.dictionary_references.is_empty() {
        return config(format!("{where_}: system {}: signal dictionaries are not supported", system.name));
    }
    if elements.components.is_empty() {
        return config(format!("{where_}: system {} has no components", system.name));
    }
    Ok(())
}

/// Each component with its FMU file and declared connectors; names unique, no '.' in them.
fn resolve_components(
    elements: &SsdElements,
    where_: &str,
    base: &Path,
    fmu_dir: Option<&Path>,
) -> Result<Vec<ComponentSpec>, Error> {
    let mut components = Vec::new();
    for c in &elements.components {
        if c.name.is_empty() || c.name.contains('.') {
            return config(format!("{where_}: component name {:?} must be non-empty and contain no '.'", c.name));
        }
        if components.iter().any(|o: &ComponentSpec| o.name == c.name) {
            return config(format!("{where_}: two components are named {}", c.name));
        }
        if let Some(t) = &c.mime_type {
            if t != "application/x-fmu-sharedlibrary" {
                return config(format!("{where_}: component {}: type {t:?} is not supported (only FMUs)", c.name));
            }
        }
        archive::check_relative_source(&c.source)
            .map_err(|e| Error::Config(format!("{where_}: component {}: {e}", c.name)))?;
        let fmu = find_fmu(where_, c, base, fmu_dir)?;
        let mut connectors = Vec::new();
        for k in c.connectors.iter().flat_map(|cs| &cs.connectors) {
            if !matches!(k.kind.as_str(), "input" | "output" | "parameter" | "calculatedParameter") {
                return config(format!(
                    "{where_}: connector {}.{}: kind {:?} is not supported",
                    c.name, k.name, k.kind
                ));
            }
            if connectors.iter().any(|o: &ConnectorSpec| o.name == k.name) {
                return config(format!("{where_}: connector {}.{} is declared twice", c.name, k.name));
            }
            connectors.push(ConnectorSpec { name: k.name.clone(), kind: k.kind.clone(), type_name: k.type_name() });
        }
        components.push(ComponentSpec { name: c.name.clone(), source: c.source.clone(), fmu, connectors });
    }
    Ok(components)
}

/// A component's FMU file: beside the ssd, else in `fmu_dir`, under the source's path below
/// resources/ (resources/fmi3/X.fmu -> <fmu_dir>/fmi3/X.fmu) or its file name.
fn find_fmu(where_: &str, c: &SsdComponent, base: &Path, fmu_dir: Option<&Path>) -> Result<PathBuf, Error> {
    let beside = base.join(&c.source);
    let below = Path::new(&c.source).strip_prefix("resources").unwrap_or(Path::new(&c.source));
    let file_name = Path::new(&c.source).file_name().map(PathBuf::from).unwrap_or_default();
    let in_dir = |d: &Path| [d.join(below), d.join(&file_name)].into_iter().find(|p| p.is_file());
    if beside.is_file() {
        Ok(beside)
    } else if let Some(found) = fmu_dir.and_then(in_dir) {
        Ok(found)
    } else {
        let also = fmu_dir.map(|d| format!(" or {}", d.join(below).display())).unwrap_or_default();
        config(format!(
            "{where_}: component {}: FMU {} not found (looked for {}{also})",
            c.name,
            c.source,
            beside.display()
        ))
    }
}

/// The parameter values: component-level bindings first, then system-level ones (the higher
/// level takes precedence), each with where it came from.
fn resolve_bindings(
    system: &SsdSystem,
    elements: &SsdElements,
    components: &[ComponentSpec],
    ssd: &Path,
    base: &Path,
) -> Result<Vec<ParameterSpec>, Error> {
    let mut parameters = Vec::new();
    for (i, c) in elements.components.iter().enumerate() {
        for (name, value, origin) in binding_values(&c.parameter_bindings, &format!("component {}", c.name), ssd, base)?
        {
            parameters.push(ParameterSpec { component: i, variable: name, value, origin });
        }
    }
    for (name, value, origin) in
        binding_values(&system.parameter_bindings, &format!("system {}", system.name), ssd, base)?
    {
        let Some((comp, var)) = name.split_once('.') else {
            return config(format!("{origin}: parameter {name:?} must be named Component.variable at system level"));
        };
        let Some(i) = components.iter().position(|c| c.name == comp) else {
            return config(format!("{origin}: parameter {name:?}: there is no component {comp:?}"));
        };
        parameters.push(ParameterSpec { component: i, variable: var.to_string(), value, origin });
    }
    Ok(parameters)
}

/// Each connection between two declared connectors of components.
fn resolve_connections(
    system: &SsdSystem,
    components: &[ComponentSpec],
    where_: &str,
) -> Result<Vec<ConnectionSpec>, Error> {
    let mut connections = Vec::new();
    for (n, k) in system.connections.iter().flat_map(|cs| &cs.connections).enumerate() {
        let text = format!(
            "{}.{} -> {}.{}",
            k.start_element.as_deref().unwrap_or("<system>"),
            k.start_connector,
            k.end_element.as_deref().unwrap_or("<system>"),
            k.end_connector
        );
        let origin = format!("{where_}: connection {} ({text})", n + 1);
        let end_of = |element: &Option<String>, connector: &str| -> Result<(usize, String), Error> {
            let Some(element) = element else {
                return config(format!("{origin}: connections to system connectors are not supported"));
            };
            let Some(i) = components.iter().position(|c| &c.name == element) else {
                return config(format!("{origin}: unknown element {element:?}"));
            };
            if !components[i].connectors.iter().any(|c| c.name == connector) {
                return config(format!("{origin}: unknown connector {element}.{connector}: it is not declared in the component's Connectors"));
            }
            Ok((i, connector.to_string()))
        };
        let start = end_of(&k.start_element, &k.start_connector)?;
        let end = end_of(&k.end_element, &k.end_connector)?;
        connections.push(ConnectionSpec { start, end });
    }
    Ok(connections)
}

/// Start and stop time, and the master's and the OSP annotations: step, output interval,
/// method, plot signals, interpolation order, the hold step.
fn resolve_experiment(de: &SsdDefaultExperiment, where_: &str) -> Result<ExperimentSpec, Error> {
    let mut experiment =
        ExperimentSpec { start: de.start_time.unwrap_or(0.0), stop: de.stop_time, ..Default::default() };
    let mut osp_step = None;
    for a in de.annotations.iter().flat_map(|a| &a.annotations) {
        if a.kind == OSP_ANNOTATION {
            match a.algorithm.as_ref().map(|alg| alg.fixed_step.as_ref()) {
                Some(Some(f)) if f.base_step_size.is_finite() && f.base_step_size > 0.0 => {
                    osp_step = Some(f.base_step_size)
                }
                Some(Some(f)) => {
                    return config(format!(
                        "{where_}: annotation {OSP_ANNOTATION}: baseStepSize {} is not a positive step",
                        f.base_step_size
                    ))
                }
                Some(None) => log::warn!("{where_}: annotation {OSP_ANNOTATION}: no FixedStepAlgorithm, ignored"),
                None => {}
            }
            continue;
        }
        if a.kind != MASTER_ANNOTATION {
            continue;
        }
        let Some(m) = &a.master else {
            return config(format!("{where_}: annotation {MASTER_ANNOTATION} has no Master element"));
        };
        experiment.step = m.step_size;
        experiment.output_interval = m.output_interval;
        if let Some(method) = &m.method {
            experiment.method = Some(method.parse().map_err(|e| Error::Config(format!("{where_}: {e}")))?);
        }
        experiment.plot = m.plot.as_deref().unwrap_or("").split_whitespace().map(String::from).collect();
        if let Some(k) = m.interpolation {
            if k > MAX_INTERPOLATION {
                return config(format!(
                    "{where_}: annotation {MASTER_ANNOTATION}: interpolation {k}: expected 0 to {MAX_INTERPOLATION}"
                ));
            }
            experiment.interpolation = Some(k);
        }
    }
    experiment.hold_step = osp_step;
    // One step for every engine: the OSP annotation's baseStepSize (libcosim's) unless the
    // master's own annotation gives one. Both given and different is a contradiction,
    // except with interpolation: engines that hold inputs need the (shorter) OSP step.
    let interpolates = experiment.interpolation.is_some_and(|k| k > 0);
    match (experiment.step, osp_step) {
        (Some(own), Some(osp)) if own != osp && !interpolates => {
            return config(format!(
            "{where_}: the {MASTER_ANNOTATION} stepSize {own} differs from the {OSP_ANNOTATION} baseStepSize {osp} (allowed only with interpolation > 0)"
        ))
        }
        (None, Some(osp)) => experiment.step = Some(osp),
        _ => {}
    }
    Ok(experiment)
}
