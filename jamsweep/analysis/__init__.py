"""Analysis of stored runs: reduce a campaign directory into tables, the fits (phi_c, the
weighted-sum model, shared exponents, P(f*)), the printed summary, the figures, and the
comparison with the report. Reads run files through jamsweep.campaign.store; runs nothing."""
