//! `#[derive(Described)]`: a struct's field doc comments as data, so that a
//! method's parameter table carries its own descriptions (SPlisHSPlasH's
//! `initParameters` keeps a description beside each parameter; here the doc
//! comment is that description, written once). The docs pages and the ROS 2
//! parameter descriptors read them through `soak_core::params::live::Described`.

use proc_macro::TokenStream;
use quote::quote;
use syn::{parse_macro_input, Data, DeriveInput, Expr, Fields, Lit, Meta};

#[proc_macro_derive(Described)]
pub fn derive_described(input: TokenStream) -> TokenStream {
    let input = parse_macro_input!(input as DeriveInput);
    let name = &input.ident;
    let (impl_generics, type_generics, where_clause) = input.generics.split_for_impl();
    let fields = match &input.data {
        Data::Struct(s) => match &s.fields {
            Fields::Named(named) => named.named.iter().collect::<Vec<_>>(),
            Fields::Unit => Vec::new(),
            Fields::Unnamed(_) => return error(name, "Described needs named fields"),
        },
        _ => return error(name, "Described applies to structs"),
    };
    let names: Vec<String> = fields.iter().filter_map(|f| f.ident.as_ref().map(|i| i.to_string())).collect();
    let docs: Vec<String> = fields.iter().map(|f| doc_of(&f.attrs)).collect();
    quote! {
        impl #impl_generics ::soak_core::params::live::Described for #name #type_generics #where_clause {
            fn field_docs() -> &'static [(&'static str, &'static str)] {
                &[#((#names, #docs)),*]
            }
        }
    }
    .into()
}

/// The `///` lines of a field, joined into one paragraph.
fn doc_of(attrs: &[syn::Attribute]) -> String {
    let lines: Vec<String> = attrs
        .iter()
        .filter(|a| a.path().is_ident("doc"))
        .filter_map(|a| match &a.meta {
            Meta::NameValue(nv) => match &nv.value {
                Expr::Lit(lit) => match &lit.lit {
                    Lit::Str(s) => Some(s.value().trim().to_string()),
                    _ => None,
                },
                _ => None,
            },
            _ => None,
        })
        .collect();
    lines.join(" ").trim().to_string()
}

fn error(name: &syn::Ident, message: &str) -> TokenStream {
    syn::Error::new(name.span(), message).to_compile_error().into()
}
