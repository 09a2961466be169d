//! Variables are declared once, with the `fmu_variables!` macro. The declaration yields the
//! plain Rust struct the model computes with, the value references, the get/set dispatch the
//! FFI layer uses, and the metadata `modelDescription.xml` is written from — so the XML and
//! the code cannot drift apart. A model's parameters come from its own `model_params!`
//! declaration (crate `model-params`), spliced in first with `#[parameters] field: Type;`.

pub use model_params::{ParamDecl, Params, Range};

// The schema's types: causality, variability and base type, as the XML spells them.
pub use fmi_model_description::{BaseType as VarType, Causality, Variability};

/// One declared variable. The value reference is its position in the declaration list.
#[derive(Clone, Copy, Debug)]
pub struct VariableDecl {
    pub name: &'static str,
    pub value_reference: u32,
    pub causality: Causality,
    /// `fixed` or `tunable` for parameters; `continuous` for Reals, `discrete` for the others.
    pub variability: Variability,
    pub var_type: VarType,
    /// SI unit of a Real (see `units`); empty for other types.
    pub unit: &'static str,
    /// The unit a person reads it in (`displayUnit`, one of `units::display_units(unit)`),
    /// empty for the SI unit itself.
    pub display_unit: &'static str,
    pub description: &'static str,
    /// For outputs: the inputs this output depends on directly (feedthrough), by name.
    pub depends_on: &'static [&'static str],
    /// The values a Real parameter may take (`min`/`max` in the XML, checked when leaving
    /// Initialization Mode); `Range::Finite` for every other variable.
    pub range: Range,
}

impl VariableDecl {
    /// The declaration of the `i`-th parameter of a `model_params!` struct, at value reference `i`.
    pub const fn from_param(p: &ParamDecl, i: usize) -> Self {
        Self {
            name: p.name,
            value_reference: i as u32,
            causality: Causality::Parameter,
            variability: Variability::Fixed,
            var_type: VarType::Real,
            unit: p.unit,
            display_unit: p.display_unit,
            description: p.description,
            depends_on: &[],
            range: p.range,
        }
    }

    /// Parameters and inputs carry start values the host may override.
    pub fn has_exact_start(&self) -> bool {
        matches!(self.causality, Causality::Parameter | Causality::Input)
    }
}

mod sealed {
    pub trait Sealed {}
    impl Sealed for f64 {}
    impl Sealed for i32 {}
    impl Sealed for bool {}
    impl Sealed for String {}
}

/// A value a declared variable can hold: f64 (Real), i32 (Integer), bool (Boolean), String.
/// Sealed: a Real is always an `f64`, which `Variables::real_offsets` relies on.
pub trait VarValue: sealed::Sealed {
    const TYPE: VarType;
    fn get_real(&self) -> Option<f64> {
        None
    }
    fn set_real(&mut self, _v: f64) -> bool {
        false
    }
    fn get_integer(&self) -> Option<i32> {
        None
    }
    fn set_integer(&mut self, _v: i32) -> bool {
        false
    }
    fn get_boolean(&self) -> Option<bool> {
        None
    }
    fn set_boolean(&mut self, _v: bool) -> bool {
        false
    }
    fn get_string(&self) -> Option<&str> {
        None
    }
    fn set_string(&mut self, _v: &str) -> bool {
        false
    }
    /// NaN and infinities are not values a physical variable can take.
    fn is_finite(&self) -> bool {
        true
    }
    /// The start value as the XML attribute text.
    fn start_text(&self) -> String;
}

/// A `Copy` scalar: its getter and setter read and write the value itself.
macro_rules! copy_var_value {
    ($t:ty, $var_type:ident, $get:ident, $set:ident, { $($rest:item)* }) => {
        impl VarValue for $t {
            const TYPE: VarType = VarType::$var_type;
            fn $get(&self) -> Option<$t> {
                Some(*self)
            }
            fn $set(&mut self, v: $t) -> bool {
                *self = v;
                true
            }
            $($rest)*
        }
    };
}

copy_var_value!(f64, Real, get_real, set_real, {
    fn is_finite(&self) -> bool {
        f64::is_finite(*self)
    }
    fn start_text(&self) -> String {
        // Rust's shortest round-trip formatting, never locale-dependent.
        format!("{self:?}")
    }
});
copy_var_value!(i32, Integer, get_integer, set_integer, {
    fn start_text(&self) -> String {
        self.to_string()
    }
});
copy_var_value!(bool, Boolean, get_boolean, set_boolean, {
    fn start_text(&self) -> String {
        self.to_string()
    }
});

impl VarValue for String {
    const TYPE: VarType = VarType::String;
    fn get_string(&self) -> Option<&str> {
        Some(self)
    }
    fn set_string(&mut self, v: &str) -> bool {
        v.clone_into(self);
        true
    }
    fn start_text(&self) -> String {
        self.clone()
    }
}

/// `real_offsets` entry of a variable that is not a Real.
pub const NOT_REAL: u32 = u32::MAX;

/// What the macro implements for a variables struct.
///
/// # Safety
/// `real_offsets()` has one entry per declaration: for a Real, the byte offset of its `f64`
/// field in `Self` (`core::mem::offset_of!`), otherwise `NOT_REAL`. `step_input_offsets()` has
/// the same entries for the Reals a host may set between steps (inputs and tunable parameters)
/// and `NOT_REAL` for all others. The FFI layer reads and writes Reals through these offsets.
/// Implement it with `fmu_variables!`, never by hand.
pub unsafe trait Variables: Clone + Default + Send + 'static {
    fn declarations() -> &'static [VariableDecl];
    /// Byte offsets of the Real fields, by value reference (see the safety contract).
    fn real_offsets() -> &'static [u32];
    /// `real_offsets`, restricted to the Reals settable in Step Mode (fmi2SetReal's hot path).
    fn step_input_offsets() -> &'static [u32];
    /// Start values as XML text, in declaration order.
    fn start_texts(&self) -> Vec<String>;
    fn get_real(&self, vr: u32) -> Option<f64>;
    fn set_real(&mut self, vr: u32, v: f64) -> bool;
    fn get_integer(&self, vr: u32) -> Option<i32>;
    fn set_integer(&mut self, vr: u32, v: i32) -> bool;
    fn get_boolean(&self, vr: u32) -> Option<bool>;
    fn set_boolean(&mut self, vr: u32, v: bool) -> bool;
    fn get_string(&self, vr: u32) -> Option<&str>;
    fn set_string(&mut self, vr: u32, v: &str) -> bool;
    /// The first variable of this causality whose value is NaN or infinite.
    fn first_non_finite(&self, causality: Causality) -> Option<&'static str>;

    /// Every Real parameter lies in its declared range, in value-reference order (finiteness
    /// first), with the messages the models have always given. The FFI layer calls it when
    /// leaving Initialization Mode; checks across parameters stay with the model.
    fn check_ranges(&self) -> Result<(), String> {
        let params = || {
            Self::declarations()
                .iter()
                .filter(|d| d.var_type == VarType::Real && d.causality == Causality::Parameter)
                .map(|d| (d, self.get_real(d.value_reference).unwrap_or(f64::NAN)))
        };
        if let Some((d, v)) = params().find(|(_, v)| !v.is_finite()) {
            return Range::Finite.check(d.name, v);
        }
        params().try_for_each(|(d, v)| d.range.check(d.name, v))
    }

    #[inline]
    fn declaration(vr: u32) -> Option<&'static VariableDecl> {
        Self::declarations().get(vr as usize)
    }
}

const PLACEHOLDER: VariableDecl = VariableDecl {
    name: "",
    value_reference: 0,
    causality: Causality::Local,
    variability: Variability::Continuous,
    var_type: VarType::Real,
    unit: "",
    display_unit: "",
    description: "",
    depends_on: &[],
    range: Range::Finite,
};

/// The declarations of a variables struct: its parameters' (value references 0..) then its own.
#[doc(hidden)]
pub const fn concat_decls<const N: usize>(params: &[ParamDecl], own: &[VariableDecl]) -> [VariableDecl; N] {
    assert!(params.len() + own.len() == N);
    let mut out = [PLACEHOLDER; N];
    let mut i = 0;
    while i < params.len() {
        out[i] = VariableDecl::from_param(&params[i], i);
        i += 1;
    }
    copy_from(&mut out, i, own);
    out
}

/// `out[at..]` = `own`: the struct's own entries after its parameters'.
const fn copy_from<T: Copy, const N: usize>(out: &mut [T; N], at: usize, own: &[T]) {
    let mut j = 0;
    while j < own.len() {
        out[at + j] = own[j];
        j += 1;
    }
}

/// The Real offsets of a variables struct: its parameters' (each `base` + the field's offset in
/// the parameter struct, or `NOT_REAL` unless `params_settable`) then its own.
#[doc(hidden)]
pub const fn concat_offsets<const N: usize>(
    base: usize,
    params: &[u32],
    params_settable: bool,
    own: &[u32],
) -> [u32; N] {
    assert!(params.len() + own.len() == N);
    let mut out = [NOT_REAL; N];
    let mut i = 0;
    while i < params.len() {
        if params_settable {
            out[i] = base as u32 + params[i];
        }
        i += 1;
    }
    copy_from(&mut out, i, own);
    out
}

/// Position of `name` in `names`, at compile time: the value reference of a declared variable.
pub const fn index_of(names: &[&str], name: &str) -> u32 {
    let mut i = 0;
    while i < names.len() {
        let candidate = names[i].as_bytes();
        let wanted = name.as_bytes();
        if candidate.len() == wanted.len() {
            let mut j = 0;
            while j < wanted.len() && candidate[j] == wanted[j] {
                j += 1;
            }
            if j == wanted.len() {
                return i as u32;
            }
        }
        i += 1;
    }
    panic!("undeclared variable")
}

#[doc(hidden)]
#[macro_export]
macro_rules! __causality {
    (parameter) => {
        $crate::Causality::Parameter
    };
    (tunable) => {
        $crate::Causality::Parameter
    };
    (input) => {
        $crate::Causality::Input
    };
    (output) => {
        $crate::Causality::Output
    };
    (local) => {
        $crate::Causality::Local
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __variability {
    (parameter, $vty:ty) => {
        $crate::Variability::Fixed
    };
    (tunable, $vty:ty) => {
        $crate::Variability::Tunable
    };
    ($kind:ident, $vty:ty) => {
        if matches!(<$vty as $crate::VarValue>::TYPE, $crate::VarType::Real) {
            $crate::Variability::Continuous
        } else {
            $crate::Variability::Discrete
        }
    };
}

/// The byte offset of field `name` if it is a Real and `keep` holds, else `NOT_REAL`.
#[doc(hidden)]
#[macro_export]
macro_rules! __real_offset {
    ($ty:ident, $name:ident, $vty:ty, $keep:expr) => {
        if matches!(<$vty as $crate::VarValue>::TYPE, $crate::VarType::Real) && $keep {
            ::core::mem::offset_of!($ty, $name) as u32
        } else {
            $crate::variables::NOT_REAL
        }
    };
}

/// Declares a model's variables once. The list may begin with `#[parameters] field: Type;`,
/// a `model_params!` struct whose parameters become the first variables (value references
/// 0.., causality parameter, fixed), held in `field`. Each further line is
/// `KIND name: TYPE = start, "unit" [in "display unit"], "description" [, depends(input, ...)];`
/// with KIND one of `parameter`, `tunable`, `input`, `output`, `local`, TYPE one of
/// `f64`, `i32`, `bool`, `String`, and unit "" for non-Real types. The display unit (e.g.
/// `"m" in "um"`) is the unit a person reads the value in, from `units::display_units`. The value reference of a
/// variable is its position in the whole list; `Struct::name` is that value reference as a
/// constant (for the lines of the macro itself).
#[macro_export]
macro_rules! fmu_variables {
    (
        $(#[$meta:meta])*
        pub struct $ty:ident {
            $( #[parameters] $pf:ident : $pty:ty ; )?
            $( $kind:ident $name:ident : $vty:ty = $start:expr, $unit:literal $(in $display:literal)?, $desc:literal
               $(, depends( $($dep:ident),* ))? ; )*
        }
    ) => {
        $(#[$meta])*
        #[allow(non_snake_case)]
        #[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
        pub struct $ty {
            $( #[doc = "The model's parameters (value references 0..)."] pub $pf: $pty, )?
            $( #[doc = $desc] pub $name: $vty, )*
        }

        impl Default for $ty {
            fn default() -> Self {
                Self { $( $pf: <$pty as Default>::default(), )? $( $name: $start.into(), )* }
            }
        }

        #[allow(non_upper_case_globals, dead_code)]
        impl $ty {
            const NAMES: &'static [&'static str] = &[$( stringify!($name) ),*];
            /// The spliced parameter declarations (value references 0..).
            const PARAM_DECLS: &'static [$crate::ParamDecl] = {
                let decls: &'static [$crate::ParamDecl] = &[];
                $( let decls = <$pty as $crate::Params>::DECLS; )?
                decls
            };
            const PARAM_COUNT: u32 = Self::PARAM_DECLS.len() as u32;
            const DECL_COUNT: usize = Self::PARAM_DECLS.len() + Self::NAMES.len();
            $( pub const $name: u32 = Self::PARAM_COUNT + $crate::index_of(Self::NAMES, stringify!($name)); )*
        }

        // SAFETY: the offsets are offset_of! of each f64 field (for the parameters: of the
        // parameter struct's field plus its own offset_of!, from `Params::OFFSETS`), NOT_REAL
        // for the others.
        #[allow(non_snake_case)]
        unsafe impl $crate::Variables for $ty {
            #[inline]
            fn real_offsets() -> &'static [u32] {
                const BASE: usize = 0 $( + ::core::mem::offset_of!($ty, $pf) )?;
                const PARAMS: &[u32] = { let o: &'static [u32] = &[]; $( let o = <$pty as $crate::Params>::OFFSETS; )? o };
                const OWN: &[u32] = &[$( $crate::__real_offset!($ty, $name, $vty, true) ),*];
                const OFFSETS: [u32; $ty::DECL_COUNT] = $crate::variables::concat_offsets(BASE, PARAMS, true, OWN);
                &OFFSETS
            }
            #[inline]
            fn step_input_offsets() -> &'static [u32] {
                const PARAMS: &[u32] = { let o: &'static [u32] = &[]; $( let o = <$pty as $crate::Params>::OFFSETS; )? o };
                const OWN: &[u32] = &[$( $crate::__real_offset!($ty, $name, $vty,
                    matches!(($crate::__causality!($kind), $crate::__variability!($kind, $vty)),
                        ($crate::Causality::Input, _) | (_, $crate::Variability::Tunable))
                ) ),*];
                // The spliced parameters are fixed: never settable in Step Mode.
                const OFFSETS: [u32; $ty::DECL_COUNT] = $crate::variables::concat_offsets(0, PARAMS, false, OWN);
                &OFFSETS
            }
            #[inline]
            fn declarations() -> &'static [$crate::VariableDecl] {
                const OWN: &[$crate::VariableDecl] = &[$(
                    $crate::VariableDecl {
                        name: stringify!($name),
                        value_reference: $ty::$name,
                        causality: $crate::__causality!($kind),
                        variability: $crate::__variability!($kind, $vty),
                        var_type: <$vty as $crate::VarValue>::TYPE,
                        unit: $unit,
                        display_unit: $crate::__display_unit!($($display)?),
                        description: $desc,
                        depends_on: &[$($( stringify!($dep) ),*)?],
                        range: $crate::Range::Finite,
                    }
                ),*];
                const DECLS: [$crate::VariableDecl; $ty::DECL_COUNT] = $crate::variables::concat_decls($ty::PARAM_DECLS, OWN);
                &DECLS
            }
            fn start_texts(&self) -> Vec<String> {
                let mut texts = Vec::with_capacity($ty::DECL_COUNT);
                $( texts.extend((0..$ty::PARAM_DECLS.len()).map(|i| {
                    $crate::VarValue::start_text(&$crate::Params::get(&self.$pf, i).unwrap_or(f64::NAN))
                })); )?
                $( texts.push($crate::VarValue::start_text(&self.$name)); )*
                texts
            }
            #[inline]
            fn get_real(&self, vr: u32) -> Option<f64> {
                $( if vr < $ty::PARAM_COUNT { return $crate::Params::get(&self.$pf, vr as usize); } )?
                match vr { $( Self::$name => $crate::VarValue::get_real(&self.$name), )* _ => None }
            }
            #[inline]
            fn set_real(&mut self, vr: u32, v: f64) -> bool {
                $( if vr < $ty::PARAM_COUNT { return $crate::Params::set(&mut self.$pf, vr as usize, v); } )?
                match vr { $( Self::$name => $crate::VarValue::set_real(&mut self.$name, v), )* _ => false }
            }
            $crate::__typed_access!(get_integer, set_integer, i32, $($name),*);
            $crate::__typed_access!(get_boolean, set_boolean, bool, $($name),*);
            $crate::__typed_access!(get_string, set_string, &str, $($name),*);
            #[inline]
            fn first_non_finite(&self, causality: $crate::Causality) -> Option<&'static str> {
                $( if causality == $crate::Causality::Parameter {
                    let bad = (0..$ty::PARAM_DECLS.len()).find(|&i| !$crate::Params::get(&self.$pf, i).is_some_and(f64::is_finite));
                    if let Some(i) = bad {
                        return Some($ty::PARAM_DECLS[i].name);
                    }
                } )?
                $( if $crate::__causality!($kind) == causality && !$crate::VarValue::is_finite(&self.$name) {
                    return Some(stringify!($name));
                } )*
                None
            }
        }
    };
}

/// The getter and setter of one non-Real type by value reference, for `fmu_variables!`: each
/// field answers through its `VarValue` (None / false when it is of another type).
#[doc(hidden)]
#[macro_export]
macro_rules! __typed_access {
    ($get:ident, $set:ident, $t:ty, $($name:ident),*) => {
        #[inline]
        fn $get(&self, vr: u32) -> Option<$t> {
            match vr { $( Self::$name => $crate::VarValue::$get(&self.$name), )* _ => None }
        }
        #[inline]
        fn $set(&mut self, vr: u32, v: $t) -> bool {
            match vr { $( Self::$name => $crate::VarValue::$set(&mut self.$name, v), )* _ => false }
        }
    };
}
