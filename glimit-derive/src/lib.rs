use proc_macro::TokenStream;
#[proc_macro_derive(IsolatorModel, attributes(isolator))]
pub fn d(_i: TokenStream) -> TokenStream {
    TokenStream::new()
}
