#!/usr/bin/env bash
# Install what the tests need, idempotently (runs as root on the CI machine):
#   - Debian's chromium + chromium-driver (only if /usr/bin/chromium is missing),
#   - node + npm (apt) if missing,
#   - playwright-core into tests/e2e/node_modules (from the committed package-lock.json; never
#     `npx playwright install`, no browser downloads),
#   - binaryen (wasm-opt, for the web build) into web/tools/node_modules.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

say() { printf 'install_test_tools: %s\n' "$*" >&2; }

apt_packages=()
[ -x /usr/bin/chromium ] || apt_packages+=(chromium chromium-driver)
command -v node >/dev/null || apt_packages+=(nodejs)
command -v npm >/dev/null || apt_packages+=(npm)
if [ ${#apt_packages[@]} -gt 0 ]; then
    say "apt-get install ${apt_packages[*]}"
    apt-get update
    DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends "${apt_packages[@]}"
fi

# npm ci only when node_modules does not match the lockfile.
npm_install() {
    local dir="$1"
    if [ -f "$dir/node_modules/.package-lock.json" ] &&
        cmp -s <(grep -v '^\s*"lockfileVersion"' "$dir/package-lock.json" | grep '"resolved"\|"integrity"' | sort) \
               <(grep '"resolved"\|"integrity"' "$dir/node_modules/.package-lock.json" | sort); then
        say "$dir/node_modules is up to date"
        return
    fi
    say "npm ci in $dir"
    # Belt and braces: playwright-core never downloads browsers, but make sure nothing does.
    (cd "$dir" && PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1 npm ci --no-audit --no-fund)
}
npm_install tests/e2e
npm_install web/tools

say "chromium: $(/usr/bin/chromium --version 2>/dev/null || echo missing)"
say "node: $(node --version), playwright-core: $(node -p "require('./tests/e2e/node_modules/playwright-core/package.json').version")"
say "wasm-opt: $(web/tools/node_modules/.bin/wasm-opt --version)"
