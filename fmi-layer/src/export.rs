//! `export_fmu!`: the `extern "C"` symbols of FMI 2.0 for one model type, generated
//! from the function table ([`crate::fmi2_functions!`]).

/// Exports every function of the FMI 2.0 table (Co-Simulation and Model Exchange)
/// for `$model` (which implements [`crate::Model`]) from the `cdylib` that invokes
/// it, and `nhwmmModelDescription` (not part of FMI: the modelDescription.xml this
/// binary was built from, NUL-terminated and static, or null if its declaration is
/// invalid; the packager writes exactly this text into the .fmu, so the XML and the
/// binary cannot disagree). Each symbol forwards to the generic implementation of
/// the same name in [`crate::abi`]; this macro holds no logic. A model without
/// Model Exchange refuses the Model Exchange functions (its instances are
/// Co-Simulation ones).
#[macro_export]
macro_rules! export_fmu {
    ($model:ty) => {
        $crate::fmi2_functions!($crate::__fmi2_export_table, $model);
    };
}

/// The expansion of [`export_fmu!`] over the table (an implementation detail).
#[doc(hidden)]
#[macro_export]
macro_rules! __fmi2_export_table {
    ([$model:ty] $(
        $section:ident { $( $v:ident = $c:ident ( $($a:ident : $t:ty),* ) $(-> $r:ty)? => $i:ident; )* }
    )*) => {
        #[allow(non_snake_case, clippy::missing_safety_doc, clippy::too_many_arguments)]
        mod __fmi2_exports {
            use super::*;
            type M = $model;
            $( $(
                #[no_mangle]
                pub unsafe extern "C" fn $c($($a: $t),*) $(-> $r)? {
                    unsafe { $crate::abi::$i::<M>($($a),*) }
                }
            )* )*
        }
    };
}
