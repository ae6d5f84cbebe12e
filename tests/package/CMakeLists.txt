# package test
