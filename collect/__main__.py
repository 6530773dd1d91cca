"""The `collect` command line (`python -m collect` == the `collect` console script).

The dispatcher only: `collect bench | merge | repair | calibrate-camera ...` go to their modules,
`collect --workers N` / `--ray-address` to `collect.distributed` (which runs `collect.cli.run`
per shard), everything else is a recording, `collect.cli.record`. Keeping the dispatch here
keeps `collect.cli` free of an import circle with the modules that build on it.
"""

from __future__ import annotations

import logging
import sys

from collect import cli


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    cli._choose_gl_backend()  # before anything loads MuJoCo
    from collect.recorder import limit_malloc_arenas

    limit_malloc_arenas()  # before the libraries start their threads (see its docstring)
    quiet = "--quiet" in argv
    if quiet:
        cli._silence_libraries()
    logging.basicConfig(
        level=logging.WARNING if quiet else logging.INFO,
        format="%(levelname)s %(name)s: %(message)s",
    )
    if argv[:1] == ["bench"]:
        from collect.bench import main as bench_main

        return bench_main(argv[1:])
    if argv[:1] == ["merge"]:
        from collect.merge import main as merge_main

        return merge_main(argv[1:])
    if argv[:1] == ["repair"]:
        from collect.repair import main as repair_main

        return repair_main(argv[1:])
    if argv[:1] == ["calibrate-camera"]:
        from collect.calibrate_camera import main as calibrate_main

        return calibrate_main(argv[1:])
    args = cli.build_parser().parse_args(argv)
    if args.workers is not None or args.ray_address is not None:
        from collect.distributed import main as distributed_main

        return distributed_main(args, argv)
    return cli.record(args)


if __name__ == "__main__":
    sys.exit(main())
