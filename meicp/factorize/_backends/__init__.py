"""One module per factorisation back-end, each registering its Factor class
(meicp.factorize.register_backend). Importing this package imports every public module in it,
in the order of their names: a new back-end is one new module here and nothing else."""
import importlib
import pkgutil

for _module in sorted(m.name for m in pkgutil.iter_modules(__path__)):
    if not _module.startswith("_"):
        importlib.import_module(f"{__name__}.{_module}")
