#!/bin/sh
# Builds the page into web/dist/ (index.html at its root): the wasm module of web/ (release,
# wasm32-unknown-unknown), its JavaScript glue by wasm-bindgen-cli (the exact version of the
# wasm-bindgen crate in Cargo.lock), the page's files and the shipped formations as presets.
set -eu
cd "$(dirname "$0")/.."
version=$(awk '/^name = "wasm-bindgen"$/ { getline; gsub(/version = |"/, ""); print; exit }' Cargo.lock)
have=$(wasm-bindgen --version 2>/dev/null | awk '{ print $2 }' || true)
if [ "$have" != "$version" ]; then
  echo "web/build.sh: wasm-bindgen-cli $version is needed (found: ${have:-none}); install it with" >&2
  echo "  cargo install wasm-bindgen-cli --version =$version --locked" >&2
  exit 2
fi
rustup target list --installed 2>/dev/null | grep -qx wasm32-unknown-unknown || {
  echo "web/build.sh: the wasm32-unknown-unknown target is missing: rustup target add wasm32-unknown-unknown" >&2
  exit 2
}
target_dir=${CARGO_TARGET_DIR:-target}
# getrandom's browser backend is chosen by a cfg flag (also in .cargo/config.toml).
RUSTFLAGS='--cfg getrandom_backend="wasm_js"' cargo build --profile wasm --target wasm32-unknown-unknown -p omniform-web
rm -rf web/dist
mkdir -p web/dist/pkg web/dist/formations
wasm-bindgen --target web --no-typescript --remove-name-section --remove-producers-section \
  --out-dir web/dist/pkg "$target_dir/wasm32-unknown-unknown/wasm/omniform_web.wasm"
cp web/www/*.html web/www/*.css web/www/*.js web/dist/
cp formations/*.json web/dist/formations/
# The presets' index: the shipped formations' names, sorted.
{
  printf '['
  sep=''
  for f in formations/*.json; do
    name=$(basename "$f" .json)
    printf '%s"%s"' "$sep" "$name"
    sep=', '
  done
  printf ']\n'
} > web/dist/formations/index.json
size=$(wc -c < web/dist/pkg/omniform_web_bg.wasm)
echo "web/build.sh: web/dist ready (wasm $size bytes)"
