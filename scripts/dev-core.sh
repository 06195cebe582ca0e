#!/usr/bin/env bash
# Developer loop: build the extension and drop it into python/fwmav so that `PYTHONPATH=python` sees the latest
# Rust and Python together without reinstalling the wheel. `--release` for benchmark-grade code.
set -euo pipefail
cd "$(dirname "$0")/.."
profile=dev; dir=debug
if [ "${1:-}" = "--release" ]; then profile=release; dir=release; fi
cargo build -p fwmav-py --profile "$profile"
suffix=$(python3 -c "import sysconfig; print(sysconfig.get_config_var('EXT_SUFFIX'))")
# Copy then rename: overwriting the file in place would crash processes that have the old one mapped.
cp "target/$dir/lib_core.so" "python/fwmav/.core-tmp$suffix"
mv -f "python/fwmav/.core-tmp$suffix" "python/fwmav/_core$suffix"
echo "python/fwmav/_core$suffix updated ($profile)"
