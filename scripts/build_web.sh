#!/usr/bin/env bash
# Build the release web app into web/dist/ (index.html + imulab_web.js + imulab_web_bg.wasm).
#
# On a fresh machine with only the Rust toolchain it installs what it needs:
#   - the wasm32-unknown-unknown target (rustup),
#   - wasm-bindgen-cli of exactly the version in Cargo.lock (cargo install, ~3 min),
#   - wasm-opt from the npm package binaryen (pinned in web/tools/package-lock.json) into
#     web/tools/node_modules (Debian's binaryen 108 produces a module that fails to load);
#     node/npm come from apt if missing.
#
# Env: IMULAB_WEB_PROFILE (cargo profile, default `web`), IMULAB_SKIP_WASM_OPT=1 (faster dev
# builds, bigger .wasm), IMULAB_WASM_BUDGET_STRICT=1 (fail over the 4 MB budget),
# CARGO_TARGET_DIR (respected).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
export PATH="$HOME/.cargo/bin:$PATH"

PROFILE="${IMULAB_WEB_PROFILE:-web}"
TARGET=wasm32-unknown-unknown
DIST=web/dist
NAME=imulab_web
MAX_WASM_BYTES=$((4 * 1000 * 1000))

say() { printf 'build_web: %s\n' "$*" >&2; }

# 1. The wasm32 target.
if ! rustup target list --installed | grep -qx "$TARGET"; then
    say "installing the $TARGET target"
    rustup target add "$TARGET"
fi

# 2. wasm-bindgen-cli matching the wasm-bindgen library in Cargo.lock exactly.
WB_VERSION="$(awk '/^name = "wasm-bindgen"$/ { getline; gsub(/version = |"/, ""); print; exit }' Cargo.lock)"
if [ -z "$WB_VERSION" ]; then
    say "cannot find wasm-bindgen in Cargo.lock"
    exit 1
fi
WB_INSTALLED="$(wasm-bindgen --version 2>/dev/null | awk '{ print $2 }' || true)"
if [ "$WB_INSTALLED" != "$WB_VERSION" ]; then
    say "installing wasm-bindgen-cli $WB_VERSION (found: ${WB_INSTALLED:-none}); takes a few minutes"
    # Without --locked: the CLI's own lockfile wants a crate version the registry lacks.
    cargo install wasm-bindgen-cli --version "$WB_VERSION"
fi

# 3. wasm-opt from npm's binaryen (project-local).
WASM_OPT="$ROOT/web/tools/node_modules/.bin/wasm-opt"
if [ "${IMULAB_SKIP_WASM_OPT:-0}" != 1 ]; then
    WANT_BINARYEN="$(grep -o '"binaryen": *"[^"]*"' web/tools/package.json | grep -o '[0-9][0-9.]*')"
    HAVE_BINARYEN="$(grep -o '"version": *"[^"]*"' web/tools/node_modules/binaryen/package.json 2>/dev/null | grep -o '[0-9][0-9.]*' || true)"
    if [ ! -x "$WASM_OPT" ] || [ "$HAVE_BINARYEN" != "$WANT_BINARYEN" ]; then
        if ! command -v npm >/dev/null; then
            say "installing node and npm (apt)"
            apt-get update
            DEBIAN_FRONTEND=noninteractive apt-get install -y nodejs npm
        fi
        say "installing binaryen $WANT_BINARYEN (npm) into web/tools"
        (cd web/tools && npm ci --no-audit --no-fund)
    fi
fi

# 4. Compile.
say "cargo build -p imulab_web --target $TARGET --profile $PROFILE"
# Flags (web_sys_unstable_apis, simd128) come from .cargo/config.toml.
cargo build -p imulab_web --lib --target "$TARGET" --profile "$PROFILE"
TARGET_DIR="${CARGO_TARGET_DIR:-}"
if [ -z "$TARGET_DIR" ]; then
    TARGET_DIR="$(cargo metadata --format-version 1 --no-deps | grep -o '"target_directory":"[^"]*"' | cut -d'"' -f4)"
fi
PROFILE_DIR="$PROFILE"
[ "$PROFILE" = dev ] && PROFILE_DIR=debug
WASM_IN="$TARGET_DIR/$TARGET/$PROFILE_DIR/$NAME.wasm"

# 5. Bindings, optimisation, page.
rm -rf "$DIST"
mkdir -p "$DIST"
say "wasm-bindgen"
wasm-bindgen --target web --no-typescript --out-dir "$DIST" --out-name "$NAME" "$WASM_IN"
WASM_OUT="$DIST/${NAME}_bg.wasm"
RAW_BEFORE=$(wc -c <"$WASM_OUT")
if [ "${IMULAB_SKIP_WASM_OPT:-0}" != 1 ]; then
    say "wasm-opt -Oz (about a minute)"
    # The Rust wasm32 target enables these features by default; wasm-opt must accept them.
    "$WASM_OPT" -Oz --enable-bulk-memory --enable-nontrapping-float-to-int --enable-sign-ext \
        --enable-mutable-globals --enable-reference-types --enable-multivalue --enable-simd \
        -o "$WASM_OUT.opt" "$WASM_OUT"
    mv "$WASM_OUT.opt" "$WASM_OUT"
fi
cp web/index.html "$DIST/index.html"
# Small sample recordings, if the app ships any, for shareable `?data=samples/<file>` links.
shopt -s nullglob
samples=(assets/*.csv assets/*.csv.gz assets/samples/*)
if [ ${#samples[@]} -gt 0 ]; then
    mkdir -p "$DIST/samples"
    cp "${samples[@]}" "$DIST/samples/"
fi

# 6. Sizes and budget.
RAW=$(wc -c <"$WASM_OUT")
GZ=$(gzip -9 -c "$WASM_OUT" | wc -c)
JS=$(wc -c <"$DIST/$NAME.js")
awk -v f="$WASM_OUT" -v raw="$RAW" -v before="$RAW_BEFORE" -v gz="$GZ" -v js="$JS" 'BEGIN {
    printf "build_web: %s: %d bytes raw (%.2f MB; %.2f MB before wasm-opt), %d bytes gzip (%.2f MB); js glue %d bytes\n",
        f, raw, raw / 1e6, before / 1e6, gz, gz / 1e6, js }'
if [ "$RAW" -gt "$MAX_WASM_BYTES" ]; then
    # The browser tests fail on it too (tests/e2e: "release .wasm within budget"); failing here
    # would stop every other test from running, so only IMULAB_WASM_BUDGET_STRICT=1 does.
    say "WARNING: the .wasm ($RAW bytes) is over the 4 MB budget ($MAX_WASM_BYTES bytes)"
    if [ "${IMULAB_WASM_BUDGET_STRICT:-0}" = 1 ]; then
        exit 1
    fi
fi
say "done: $DIST"
