# The paper-fit profile (docs/model.md §17): the reading of the open questions that the
# fidelity study (docs/fidelity.md, make explore) found to reproduce more of the paper's
# claims than the literal defaults. Applied over configs/defaults.yaml and before an
# experiment file's keys: abm run --profile paper_fit, make paper PROFILE=paper_fit.
# Only the category game's matching changes; for the naming games and foraging the study
# found no reading that reproduces more claims than the literal one, so they keep it.
category_match: overlap
