// csv: placeholder
