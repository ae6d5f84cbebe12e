// text_source: placeholder
