"""The learned DWA candidate selector. `features` is numpy-only; the model (torch) lands with
the learned-DWA issue."""
