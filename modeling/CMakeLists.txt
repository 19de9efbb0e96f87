# The polynomial footprint model: fit, evaluate, select order, robust fit.
# Sources arrive with the modelling issue.
brushlab_add_library(NAME modeling PUBLIC_LINK_LIBS brushlab_datasets)
