//! What the Model Exchange method needs from a modelDescription.xml, either version: whether
//! it has a `<ModelExchange>` element, its number of continuous states (FMI 2.0: the
//! `<Derivatives>` unknowns; FMI 3.0: the `<ContinuousStateDerivative>` elements) and of event
//! indicators (FMI 2.0: `numberOfEventIndicators`; FMI 3.0: the `<EventIndicator>` elements).

use serde::de::IgnoredAny;
use serde::Deserialize;

#[derive(Deserialize)]
struct Document {
    #[serde(rename = "@numberOfEventIndicators", default)]
    number_of_event_indicators: Option<usize>,
    #[serde(rename = "ModelExchange", default)]
    model_exchange: Option<IgnoredAny>,
    #[serde(rename = "ModelStructure", default)]
    structure: Option<Structure>,
}

#[derive(Deserialize, Default)]
struct Structure {
    #[serde(rename = "Derivatives", default)]
    derivatives: Option<Unknowns>,
    #[serde(rename = "ContinuousStateDerivative", default)]
    continuous_state_derivatives: Vec<IgnoredAny>,
    #[serde(rename = "EventIndicator", default)]
    event_indicators: Vec<IgnoredAny>,
}

#[derive(Deserialize, Default)]
struct Unknowns {
    #[serde(rename = "Unknown", default)]
    unknowns: Vec<IgnoredAny>,
}

/// An FMU's Model Exchange dimensions: (continuous states, event indicators); `None` when it
/// does not offer Model Exchange.
pub fn dimensions(model_description_xml: &str) -> Result<Option<(usize, usize)>, String> {
    let doc: Document = quick_xml::de::from_str(model_description_xml).map_err(|e| e.to_string())?;
    if doc.model_exchange.is_none() {
        return Ok(None);
    }
    let structure = doc.structure.unwrap_or_default();
    let fmi2_states = structure.derivatives.map_or(0, |d| d.unknowns.len());
    let states = fmi2_states + structure.continuous_state_derivatives.len();
    let indicators = doc.number_of_event_indicators.unwrap_or(0) + structure.event_indicators.len();
    Ok(Some((states, indicators)))
}

#[cfg(test)]
mod tests {
    use super::dimensions;

    #[test]
    fn both_versions_give_their_states_and_indicators() {
        let fmi2 = r#"<fmiModelDescription fmiVersion="2.0" numberOfEventIndicators="3">
            <ModelExchange modelIdentifier="M"/><CoSimulation modelIdentifier="M"/>
            <ModelVariables/>
            <ModelStructure><Outputs><Unknown index="1"/></Outputs>
              <Derivatives><Unknown index="2"/><Unknown index="4"/></Derivatives></ModelStructure>
            </fmiModelDescription>"#;
        assert_eq!(dimensions(fmi2), Ok(Some((2, 3))));
        let fmi3 = r#"<fmiModelDescription fmiVersion="3.0">
            <ModelExchange modelIdentifier="M"/><ModelVariables/>
            <ModelStructure><Output valueReference="1"/>
              <ContinuousStateDerivative valueReference="2"/><EventIndicator valueReference="5"/>
              <EventIndicator valueReference="6"/></ModelStructure>
            </fmiModelDescription>"#;
        assert_eq!(dimensions(fmi3), Ok(Some((1, 2))));
        let cs_only = r#"<fmiModelDescription fmiVersion="2.0"><CoSimulation modelIdentifier="M"/>
            <ModelVariables/><ModelStructure/></fmiModelDescription>"#;
        assert_eq!(dimensions(cs_only), Ok(None));
    }
}
