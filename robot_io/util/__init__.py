"""What every package of the library shares and no robot needs: typed configs loaded from YAML
(:mod:`.config`, with the type checks of their fields in :mod:`.field_checks` and the bounded
YAML parser in :mod:`.bounded_yaml`), argument checks (:mod:`.validation`), small numeric helpers
(:mod:`.numeric`), plain JSON data from numpy values and NaN (:mod:`.json_safe`), the base of
the stop-reason enums (:mod:`.reasons`) and the command-line helpers every tool uses
(:mod:`.cli`)."""
