//! `#[derive(Interface)]`: a struct whose fields are FMU variables, for
//! `fmi_layer` (which re-exports it; the documentation and examples are
//! `fmi_layer::declare`'s).
//!
//! Per field, `#[fmi(...)]` says:
//! - the causality: `input`, `output`, `parameter` or `calculated_parameter`; or
//!   `flatten` (a nested block: the field's type derives `Interface` too), or
//!   `flatten(with = path::Block)` (a block written by hand for a type of
//!   another crate, such as the robot's parameters);
//! - `tunable`; `unit = "m"`; `min = expr`, `max = expr` (an `f64` or `i32`
//!   expression); `name = "Kp"` (the FMI name, if it is not the field's);
//! - `deps(Type::field, ...)`: the initial dependencies, as field paths checked at
//!   compile time (`deps()`: none);
//! - `derivative(Type::field)` instead of a causality: the time derivative of the
//!   continuous state `Type::field` (a continuous local Real, Model Exchange).
//!
//! The description is the field's doc comment. Start values come from the
//! struct's `Default`.

use proc_macro::TokenStream;
use proc_macro2::TokenStream as Tokens;
use quote::{format_ident, quote};
use syn::{parse_macro_input, Data, DeriveInput, Expr, Fields, Ident, LitStr, Path, Type};

/// See the crate documentation.
#[proc_macro_derive(Interface, attributes(fmi))]
pub fn derive_interface(input: TokenStream) -> TokenStream {
    let input = parse_macro_input!(input as DeriveInput);
    match expand(&input) {
        Ok(t) => t.into(),
        Err(e) => e.to_compile_error().into(),
    }
}

// one per field, at compile time: the size difference costs nothing
#[allow(clippy::large_enum_variant)]
enum Kind {
    Leaf {
        causality: Ident,
        tunable: bool,
        unit: String,
        min: Option<Expr>,
        max: Option<Expr>,
        deps: Option<Vec<Path>>,
        derivative: Option<Path>,
        name: String,
        description: String,
    },
    Flatten {
        block: Type,
    },
}

struct Field {
    ident: Ident,
    ty: Type,
    vis: syn::Visibility,
    kind: Kind,
}

fn doc_of(attrs: &[syn::Attribute]) -> String {
    let lines: Vec<String> = attrs
        .iter()
        .filter(|a| a.path().is_ident("doc"))
        .filter_map(|a| match &a.meta {
            syn::Meta::NameValue(nv) => match &nv.value {
                Expr::Lit(syn::ExprLit {
                    lit: syn::Lit::Str(s),
                    ..
                }) => Some(s.value().trim().to_owned()),
                _ => None,
            },
            _ => None,
        })
        .filter(|l| !l.is_empty())
        .collect();
    lines.join(" ")
}

fn parse_field(f: &syn::Field) -> syn::Result<Field> {
    let ident = f
        .ident
        .clone()
        .ok_or_else(|| syn::Error::new_spanned(f, "Interface needs named fields"))?;
    let mut causality: Option<Ident> = None;
    let mut flatten: Option<Type> = None;
    let mut tunable = false;
    let mut unit = String::new();
    let mut min = None;
    let mut max = None;
    let mut deps = None;
    let mut derivative = None;
    let mut name = ident.to_string();
    for attr in f.attrs.iter().filter(|a| a.path().is_ident("fmi")) {
        attr.parse_nested_meta(|meta| {
            let key = meta
                .path
                .get_ident()
                .map(Ident::to_string)
                .unwrap_or_default();
            match key.as_str() {
                "input" | "output" | "parameter" | "calculated_parameter" => {
                    let c = match key.as_str() {
                        "input" => "Input",
                        "output" => "Output",
                        "parameter" => "Parameter",
                        _ => "CalculatedParameter",
                    };
                    causality = Some(format_ident!("{c}"));
                }
                "flatten" => {
                    let mut block = f.ty.clone();
                    if meta.input.peek(syn::token::Paren) {
                        meta.parse_nested_meta(|inner| {
                            if inner.path.is_ident("with") {
                                block = inner.value()?.parse()?;
                                Ok(())
                            } else {
                                Err(inner.error("expected `with = path::Block`"))
                            }
                        })?;
                    }
                    flatten = Some(block);
                }
                "derivative" => {
                    let content;
                    syn::parenthesized!(content in meta.input);
                    derivative = Some(Path::parse_mod_style(&content)?);
                    causality = Some(format_ident!("Local"));
                }
                "tunable" => tunable = true,
                "unit" => unit = meta.value()?.parse::<LitStr>()?.value(),
                "name" => name = meta.value()?.parse::<LitStr>()?.value(),
                "min" => min = Some(meta.value()?.parse::<Expr>()?),
                "max" => max = Some(meta.value()?.parse::<Expr>()?),
                "deps" => {
                    let mut list = Vec::new();
                    let content;
                    syn::parenthesized!(content in meta.input);
                    let paths = content.parse_terminated(Path::parse_mod_style, syn::Token![,])?;
                    list.extend(paths);
                    deps = Some(list);
                }
                _ => return Err(meta.error("unknown fmi attribute")),
            }
            Ok(())
        })?;
    }
    let kind = match (causality, flatten) {
        (Some(causality), None) => Kind::Leaf {
            causality,
            tunable,
            unit,
            min,
            max,
            deps,
            derivative,
            name,
            description: doc_of(&f.attrs),
        },
        (None, Some(block)) => Kind::Flatten { block },
        _ => {
            return Err(syn::Error::new_spanned(
                f,
                "each field needs exactly one of #[fmi(input | output | parameter | calculated_parameter | derivative(..) | flatten)]",
            ))
        }
    };
    Ok(Field {
        ident,
        ty: f.ty.clone(),
        vis: f.vis.clone(),
        kind,
    })
}

/// `Type::field` as the dependency's FMI name, with a compile-time check that
/// `Type`'s value has `field`.
fn dep_name(path: &Path) -> syn::Result<Tokens> {
    let mut segments: Vec<_> = path.segments.iter().cloned().collect();
    let field = segments
        .pop()
        .ok_or_else(|| syn::Error::new_spanned(path, "expected Type::field"))?
        .ident;
    if segments.is_empty() {
        return Err(syn::Error::new_spanned(path, "expected Type::field"));
    }
    let ty = Path {
        leading_colon: path.leading_colon,
        segments: segments.into_iter().collect(),
    };
    let field_str = field.to_string();
    Ok(quote! {{
        let _ = |s: &<#ty as ::fmi_layer::declare::Block>::Value| {
            let _ = &s.#field;
        };
        <#ty as ::fmi_layer::declare::Block>::fmi_name(#field_str).unwrap_or(#field_str)
    }})
}

fn expand(input: &DeriveInput) -> syn::Result<Tokens> {
    let name = &input.ident;
    let vis = &input.vis;
    let Data::Struct(data) = &input.data else {
        return Err(syn::Error::new_spanned(input, "Interface is for structs"));
    };
    let Fields::Named(named) = &data.fields else {
        return Err(syn::Error::new_spanned(
            input,
            "Interface needs named fields",
        ));
    };
    let fields = named
        .named
        .iter()
        .map(parse_field)
        .collect::<syn::Result<Vec<_>>>()?;
    let vars = format_ident!("{name}Vars");

    let mut var_fields = Vec::new();
    let mut at_fields = Vec::new();
    let mut counts = Vec::new();
    let mut declares = Vec::new();
    let mut reads = Vec::new();
    let mut writes = Vec::new();
    let mut names = Vec::new();
    for f in &fields {
        let (ident, ty, fvis) = (&f.ident, &f.ty, &f.vis);
        match &f.kind {
            Kind::Leaf {
                causality,
                tunable,
                unit,
                min,
                max,
                deps,
                derivative,
                name: fmi_name,
                description,
            } => {
                let doc = format!("`{fmi_name}`: {description}");
                var_fields.push(quote! {
                    #[doc = #doc]
                    #fvis #ident: ::fmi_layer::declare::Var<#ty>
                });
                at_fields.push(quote! {
                    #ident: ::fmi_layer::declare::Var::declared_at({ let v = vr; vr += 1; v })
                });
                counts.push(quote!(1));
                let min = match min {
                    Some(e) => quote!(::fmi_layer::declare::bound(#e)),
                    None => quote!(::std::option::Option::None),
                };
                let max = match max {
                    Some(e) => quote!(::fmi_layer::declare::bound(#e)),
                    None => quote!(::std::option::Option::None),
                };
                let deps = match deps {
                    None => quote!(::std::option::Option::None),
                    Some(list) if list.is_empty() => quote!(::std::option::Option::Some(&[])),
                    Some(list) => {
                        let names = list.iter().map(dep_name).collect::<syn::Result<Vec<_>>>()?;
                        quote!(::fmi_layer::declare::deps(::std::vec![#(#names),*]))
                    }
                };
                let derivative = match derivative {
                    None => quote!(::std::option::Option::None),
                    Some(p) => {
                        let state = dep_name(p)?;
                        quote!(::std::option::Option::Some(#state))
                    }
                };
                declares.push(quote! {
                    out.push(::fmi_layer::declare::decl::<#ty>(
                        ::fmi_layer::declare::Spec {
                            name: #fmi_name,
                            causality: ::fmi_layer::model_description::Causality::#causality,
                            tunable: #tunable,
                            unit: #unit,
                            description: #description,
                            min: #min,
                            max: #max,
                            initial_deps: #deps,
                            derivative: #derivative,
                        },
                        &value.#ident,
                    ));
                });
                reads.push(quote! {
                    #ident: <#ty as ::fmi_layer::declare::Variable>::read(values, vars.#ident)?
                });
                writes.push(quote! {
                    <#ty as ::fmi_layer::declare::Variable>::write(&value.#ident, values, vars.#ident);
                });
                let field_str = ident.to_string();
                names.push(quote!(#field_str => ::std::option::Option::Some(#fmi_name)));
            }
            Kind::Flatten { block } => {
                let doc = format!("The variables of `{ident}`.");
                var_fields.push(quote! {
                    #[doc = #doc]
                    #fvis #ident: <#block as ::fmi_layer::declare::Block>::Vars
                });
                at_fields.push(quote! {
                    #ident: {
                        let v = <<#block as ::fmi_layer::declare::Block>::Vars>::at(vr);
                        vr += <#block as ::fmi_layer::declare::Block>::COUNT;
                        v
                    }
                });
                counts.push(quote!(<#block as ::fmi_layer::declare::Block>::COUNT));
                declares.push(quote! {
                    <#block as ::fmi_layer::declare::Block>::declare(&value.#ident, out);
                });
                reads.push(quote! {
                    #ident: <#block as ::fmi_layer::declare::Block>::read(&vars.#ident, values)?
                });
                writes.push(quote! {
                    <#block as ::fmi_layer::declare::Block>::write(&value.#ident, &vars.#ident, values);
                });
            }
        }
    }
    // runs of consecutive f64 fields: one slice read or write per run (the per-step
    // path of a block of Reals), the other fields one by one
    let is_f64 = |f: &Field| {
        matches!(f.kind, Kind::Leaf { .. })
            && matches!(&f.ty, Type::Path(p) if p.qself.is_none() && p.path.is_ident("f64"))
    };
    let mut runs: Vec<(bool, Vec<usize>)> = Vec::new();
    for (i, f) in fields.iter().enumerate() {
        let real = is_f64(f);
        match runs.last_mut() {
            Some((true, run)) if real => run.push(i),
            _ => runs.push((real, vec![i])),
        }
    }
    let mut run_reads = Vec::new();
    let mut field_inits = Vec::new();
    let mut run_writes = Vec::new();
    for (k, (real, run)) in runs.iter().enumerate() {
        if *real && run.len() > 1 {
            let n = run.len();
            let first = &fields[run[0]].ident;
            let tmp = format_ident!("__run{k}");
            run_reads.push(quote! {
                let #tmp: [f64; #n] = values.real_run(vars.#first);
            });
            for (j, i) in run.iter().enumerate() {
                let ident = &fields[*i].ident;
                field_inits.push(quote!(#ident: #tmp[#j]));
            }
            let idents = run.iter().map(|i| &fields[*i].ident);
            run_writes.push(quote! {
                values.set_real_run(vars.#first, [#(value.#idents),*]);
            });
        } else {
            for i in run {
                field_inits.push(reads[*i].clone());
                run_writes.push(writes[*i].clone());
            }
        }
    }
    let vars_doc = format!("The typed handles of [`{name}`]'s variables.");
    Ok(quote! {
        #[doc = #vars_doc]
        #[derive(Debug, Clone, Copy, PartialEq, Eq)]
        #[allow(non_snake_case)]
        #vis struct #vars {
            #(#var_fields,)*
        }

        impl #vars {
            /// The handles with the block's first variable at value reference `first`.
            #[allow(unused_assignments, unused_mut, clippy::let_and_return)]
            pub const fn at(first: u32) -> Self {
                let mut vr = first;
                Self { #(#at_fields,)* }
            }

            /// The block's values.
            #[inline]
            pub fn read(&self, values: &::fmi_layer::Values) -> ::std::result::Result<#name, ::std::string::String> {
                <#name as ::fmi_layer::declare::Block>::read(self, values)
            }

            /// Writes the block's values.
            #[inline]
            pub fn write(&self, values: &mut ::fmi_layer::Values, value: &#name) {
                <#name as ::fmi_layer::declare::Block>::write(value, self, values)
            }
        }

        impl ::fmi_layer::declare::Block for #name {
            type Value = #name;
            type Vars = #vars;
            const COUNT: u32 = 0 #(+ #counts)*;

            fn declare(value: &Self::Value, out: &mut ::std::vec::Vec<::fmi_layer::model_description::VarDecl>) {
                #(#declares)*
            }

            #[inline]
            fn read(vars: &Self::Vars, values: &::fmi_layer::Values) -> ::std::result::Result<Self::Value, ::std::string::String> {
                #(#run_reads)*
                ::std::result::Result::Ok(#name { #(#field_inits,)* })
            }

            #[inline]
            fn write(value: &Self::Value, vars: &Self::Vars, values: &mut ::fmi_layer::Values) {
                #(#run_writes)*
            }

            fn fmi_name(field: &str) -> ::std::option::Option<&'static str> {
                match field {
                    #(#names,)*
                    _ => ::std::option::Option::None,
                }
            }
        }
    })
}
