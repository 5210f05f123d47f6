# Sourced by the long-run drivers (paper_budget_runs.sh, faithful_comparison_runs.sh): make sure the
# frozen checkout they train from is there, at its commit, unchanged, and the one that Python imports.
#
#   here=...; COMMIT=...; FROZEN=...; PYTHON=...; source "$here/benchmarks/frozen_checkout.sh"
#
# sets `want` (the full commit id) and `packages` (the library versions beside the frozen code), or
# exits with a one-line reason. A worktree whose registration was lost (a new clone of this
# repository) is repaired, else made again at the same commit (same code; the run folders live
# elsewhere and resume as they were).
if [ -d "$FROZEN" ] && ! git -C "$FROZEN" rev-parse HEAD >/dev/null 2>&1; then
    git -C "$here" worktree repair "$FROZEN" >/dev/null 2>&1 || true
    if ! git -C "$FROZEN" rev-parse HEAD >/dev/null 2>&1; then
        mv "$FROZEN" "$FROZEN.broken.$(date +%s)"
        git -C "$here" worktree prune
    fi
fi
if [ ! -d "$FROZEN" ]; then
    mkdir -p "$(dirname "$FROZEN")"
    git -C "$here" worktree add --detach "$FROZEN" "$COMMIT"
fi
want=$(git -C "$here" rev-parse "$COMMIT^{commit}")
[ "$(git -C "$FROZEN" rev-parse HEAD)" = "$want" ] || { echo "$0: $FROZEN is not at $COMMIT" >&2; exit 1; }
[ -z "$(git -C "$FROZEN" status --porcelain --untracked-files=no)" ] || { echo "$0: $FROZEN has changes" >&2; exit 1; }
imported=$(cd "$FROZEN" && "$PYTHON" -c 'import sb3_fog; print(sb3_fog.__file__)')
[ "$imported" = "$FROZEN/sb3_fog/__init__.py" ] || { echo "$0: runs would import $imported" >&2; exit 1; }
packages=$(cd "$FROZEN" && "$PYTHON" -c 'import importlib.metadata as m; print(" ".join(f"{p}=={m.version(p)}" for p in ("torch", "numpy", "stable-baselines3", "gymnasium", "mujoco")))')
