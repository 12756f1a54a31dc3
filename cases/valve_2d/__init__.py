"""Two leaflets in a channel: the 2-D check of the fictitious-domain valve path
(docs/references.md section 7, last item; CGS units)."""
