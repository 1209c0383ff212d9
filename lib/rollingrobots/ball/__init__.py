"""The rolling ball (and disk) driven by point masses on internal rails (Putkaradze & Rogers)."""
